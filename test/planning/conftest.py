"""Maps the planning tests share: the course map and small synthetic circuits drawn in numpy."""
import os

import pytest

from project4.maps import load_map
from project4.planning.map_rotation import RotatedMap
from data_paths import COURSE_MAP, ROOM_MAP, require


@pytest.fixture(scope='session')
def course_rot():
    return RotatedMap.from_occupancy(load_map(COURSE_MAP))


@pytest.fixture(scope='session')
def room_rot():
    require(ROOM_MAP)
    return RotatedMap.from_occupancy(load_map(ROOM_MAP))
