"""Fixtures: the synthetic room of room_world.py and a scan simulator on it."""
import pytest

from room_world import ScanSim, room_map


@pytest.fixture(scope='session')
def room():
    return room_map()


@pytest.fixture(scope='session')
def scan_sim(room):
    return ScanSim(room)
