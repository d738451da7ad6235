"""The course's rotated map matrix agrees with map_server's OccupancyGrid on the same world points."""
import os

import cv2
import numpy as np
import pytest

from project4.maps import OccupancyMap, load_map, save_map
from project4.planning.map_rotation import RotatedMap, rotate_image
from project4.testing import seeded_rng
from data_paths import COURSE_MAP


def _maps(tmp_path):
    course = COURSE_MAP
    rng = seeded_rng(3)
    data = np.where(rng.random((70, 130)) < 0.3, 100, 0).astype(np.int8)  # 130 wide (x), 70 high (y)
    data[:5, :] = -1
    other = save_map(OccupancyMap(data, 0.1, (2.35, -7.05, 0.0)), str(tmp_path / 'odd'))
    return [course, other]


@pytest.mark.parametrize('which', [0, 1])
def test_rotated_cells_agree_with_occupancy_grid(tmp_path, which):
    yaml_path = _maps(tmp_path)[which]
    grid = load_map(yaml_path)
    rot = RotatedMap.from_occupancy(grid)
    assert rot.shape == (grid.width, grid.height)
    rng = seeded_rng(which)
    i = rng.integers(0, rot.shape[0], 500)
    j = rng.integers(0, rot.shape[1], 500)
    x, y = rot.index_to_world(i, j)
    gi, gj = grid.world_to_cell(x, y)
    np.testing.assert_array_equal(gi, i)
    np.testing.assert_array_equal(gj, j)
    np.testing.assert_array_equal(rot.values[i, j], grid.data[gj, gi])
    cx, cy = grid.cell_to_world(gi, gj)
    np.testing.assert_allclose(x, cx, atol=1e-9)
    np.testing.assert_allclose(y, cy, atol=1e-9)
    ri, rj = rot.world_to_index(x + 0.2 * grid.resolution, y - 0.3 * grid.resolution)
    np.testing.assert_array_equal(ri, i)
    np.testing.assert_array_equal(rj, j)


@pytest.mark.parametrize('which', [0, 1])
def test_course_transpose_flip_matches(tmp_path, which):
    """The course's cv::transpose + cv::flip(code 1) of the raw image is the same matrix."""
    yaml_path = _maps(tmp_path)[which]
    import yaml
    with open(yaml_path) as f:
        image_name = yaml.safe_load(f)['image']
    image = cv2.imread(os.path.join(os.path.dirname(yaml_path), image_name), cv2.IMREAD_GRAYSCALE)
    rotated_image = rotate_image(image)
    rot = RotatedMap.from_occupancy(load_map(yaml_path))
    assert rotated_image.shape == rot.shape
    # dark pixels (walls) are exactly the occupied cells
    occ = (255.0 - rotated_image) / 255.0 > 0.65
    np.testing.assert_array_equal(occ, rot.values == 100)


def test_course_constants():
    rot = RotatedMap.from_occupancy(load_map(COURSE_MAP))
    assert rot.shape == (179, 540)
    assert rot.map_origin_y == pytest.approx(269.5)
    assert rot.map_origin_x == pytest.approx(89.5)
    # the start (-3.5, 12.0) is free, the outer wall at x = -4.5 is not
    i, j = rot.world_to_index(-3.5, 12.0)
    assert not rot.occupied[i, j]
    i, j = rot.world_to_index(-4.45, 0.0)
    assert rot.occupied[i, j]


def test_dilation_grows_by_margin():
    occ = np.zeros((30, 30), np.int8)
    occ[15, 15] = 100
    rot = RotatedMap.from_occupancy(OccupancyMap(occ, 0.05, (0, 0, 0)))
    d = rot.dilated(5)
    assert d[10:21, 10:21].all()
    assert not d[15, 21] and not d[9, 15]
    assert d[0, :].all()  # beyond the map counts as occupied
