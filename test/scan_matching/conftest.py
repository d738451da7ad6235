"""Fixtures of the scan-matching tests: a room and a corridor (lsm_worlds builds them)."""
import pytest

from lsm_worlds import box_world


@pytest.fixture(scope='session')
def room():
    """An 8 m x 6 m room with three boxes: every direction well constrained."""
    return box_world(8.0, 6.0, boxes=[(5.0, 1.0, 5.6, 1.4), (1.2, 4.0, 1.5, 4.9), (3.0, 0.2, 3.4, 0.9)])


@pytest.fixture(scope='session')
def corridor():
    """A 40 m long, 1.8 m wide featureless corridor (y in [0.2, 2.0]): degenerate along x mid-way."""
    return box_world(40.0, 2.2)

