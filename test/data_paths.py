"""Where the tests find their inputs.

The course track is the project's own drawing (`maps/`). Real logs, the course's room map and RGB-D frames
are optional inputs beside the repository (`../shared/data`): a test that needs one is marked `needs(path)`
and skips without it, with a reason that the run's closing summary counts.
"""
import os

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))
MAPS = os.path.join(REPO, 'maps')
COURSE_MAP = os.path.join(MAPS, 'mymap.yaml')
SHARED_DATA = os.path.realpath(os.path.join(REPO, '..', 'shared', 'data'))
LOGS = os.path.join(SHARED_DATA, 'logs')
COURSE_DATA = os.path.join(SHARED_DATA, 'course')
ROOM_MAP = os.path.join(COURSE_DATA, 'room', 'room.yaml')
RGBD = os.path.join(SHARED_DATA, 'rgbd')

MISSING_DATA = 'data not present'   # every skip for a missing input says this (counted by conftest.py)


def missing_reason(path):
    return f'{MISSING_DATA}: {path}'


def needs(*paths):
    """Skip marker: the test needs these files or folders."""
    absent = [p for p in paths if not os.path.exists(p)]
    return pytest.mark.skipif(bool(absent), reason=missing_reason(absent[0]) if absent else '')


def require(*paths):
    """Skip the running test (or fixture) unless these files or folders exist."""
    for p in paths:
        if not os.path.exists(p):
            pytest.skip(missing_reason(p))
