"""Maps shared by the planning tests: the course map and small synthetic circuits drawn in numpy."""
import os

import pytest

from project4.maps import load_map
from project4.planning.map_rotation import RotatedMap

COURSE_DIR = os.path.join(os.path.dirname(__file__), '..', '..', '..', 'shared', 'data', 'course')


@pytest.fixture(scope='session')
def course_rot():
    return RotatedMap.from_occupancy(load_map(os.path.join(COURSE_DIR, 'mymap.yaml')))


@pytest.fixture(scope='session')
def room_rot():
    return RotatedMap.from_occupancy(load_map(os.path.join(COURSE_DIR, 'room', 'room.yaml')))
