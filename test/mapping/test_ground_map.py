"""The ground map: colours recovered from synthetic frames, the distance-weighted mean, coverage, atomic save."""
import dataclasses
import math
import os

import numpy as np
import pytest

from project4.mapping.ground_map import GroundMap, GroundMapConfig
from project4.maps import OccupancyMap
from project4.maps import map_io
from project4.maps.floor_texture import FloorTexture, load_floor_texture
from project4.maps.occupancy import FREE, UNKNOWN
from project4.perception.pinhole import PinholeCamera
from project4.testing import seeded_rng

# A camera looking straight down: optical z = world -z, optical x = world x, optical y = world -y.
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])


def looking_down(x, y, height):
    """4x4 map <- optical of a camera at (x, y, height) looking straight down."""
    t = np.eye(4)
    t[:3, :3] = DOWN
    t[:3, 3] = (x, y, height)
    return t


def synthetic_frame(texture, camera, map_from_optical):
    """Depth and colour of a flat floor z = 0 seen by `camera` at `map_from_optical`, coloured by `texture`."""
    rays = camera.pixel_rays() @ map_from_optical[:3, :3].T  # map-frame direction per unit depth
    depth = -map_from_optical[2, 3] / rays[..., 2]
    points = map_from_optical[:3, 3] + rays * depth[..., None]
    return depth.astype(np.float32), texture.colour_at(points[..., 0], points[..., 1])


def random_texture(rng, shape=(60, 80), resolution=0.05, origin=(-2.0, -1.5, 0.0)):
    return FloorTexture(rng.integers(0, 256, shape + (3,)).astype(np.uint8), resolution, origin)


def test_colours_of_a_synthetic_floor_are_recovered():
    rng = seeded_rng(3)
    texture = random_texture(rng)
    camera = PinholeCamera.from_fov(160, 120, math.radians(80))
    ground = GroundMap(texture.width, texture.height, texture.resolution, texture.origin)
    for x, y in ((-0.5, 0.0), (0.6, -0.3), (0.2, 0.5)):
        t = looking_down(x, y, 1.2 + 0.3 * x)
        depth, rgb = synthetic_frame(texture, camera, t)
        assert ground.add_frame(np.ones(depth.shape, bool), rgb, depth, camera, t) == depth.size
    seen = ground.seen
    assert seen.sum() > 1000
    diff = np.abs(ground.colour()[seen].astype(int) - texture.image[seen].astype(int))
    # every sample of a cell is that cell's colour, but for points within float rounding of a cell edge
    assert np.mean(np.all(diff == 0, axis=1)) > 0.99
    assert diff.mean() < 0.5


def test_overlapping_views_average_with_inverse_square_distance_weights():
    camera = PinholeCamera(1, 1, 100.0, 100.0, 0.0, 0.0)  # one pixel looking along its optical axis
    ground = GroundMap(10, 10, 0.1, (0.0, 0.0, 0.0))
    for height, colour in ((1.0, (200, 0, 0)), (2.0, (0, 200, 0))):
        rgb = np.array([[colour]], np.uint8)
        ground.add_frame(np.ones((1, 1), bool), rgb, np.array([[height]]), camera, looking_down(0.55, 0.35, height))
    # weights 1 / 1^2 and 1 / 2^2: (200 * 1 + 0 * 0.25) / 1.25 = 160, (0 + 200 * 0.25) / 1.25 = 40
    np.testing.assert_array_equal(ground.colour()[3, 5], [160, 40, 0])
    assert ground.seen.sum() == 1
    flat = GroundMap(10, 10, 0.1, config=GroundMapConfig(distance_weight_power=0.0))
    for height, colour in ((1.0, (200, 0, 0)), (2.0, (0, 200, 0))):
        flat.add_frame(np.ones((1, 1), bool), np.array([[colour]], np.uint8), np.array([[height]]), camera,
                       looking_down(0.55, 0.35, height))
    np.testing.assert_array_equal(flat.colour()[3, 5], [100, 100, 0])  # power 0: the plain mean


def test_only_masked_pixels_in_depth_range_are_laid():
    rng = seeded_rng(4)
    texture = random_texture(rng)
    camera = PinholeCamera.from_fov(40, 30, math.radians(60))
    t = looking_down(0.0, 0.0, 1.0)
    depth, rgb = synthetic_frame(texture, camera, t)
    mask = np.zeros(depth.shape, np.uint8)
    mask[:, :20] = 255
    depth[0, :] = np.nan
    depth[1, :] = 9.0  # beyond max_depth
    ground = GroundMap(texture.width, texture.height, texture.resolution, texture.origin)
    assert ground.add_frame(mask, rgb, depth, camera, t) == 20 * 28
    labels = GroundMap(texture.width, texture.height, texture.resolution, texture.origin,
                       GroundMapConfig(ground_value=1))
    assert labels.add_frame((mask > 0).astype(np.uint8), rgb, depth, camera, t) == 20 * 28
    # the laid cells lie on the masked half: image columns left of the centre, world x < 0 (the camera's x)
    cols = np.flatnonzero(ground.seen.any(axis=0))
    assert texture.origin[0] + cols.max() * texture.resolution < 0.0


def test_bad_frames_raise_value_error():
    camera = PinholeCamera.from_fov(40, 30, math.radians(60))
    ground = GroundMap(20, 20, 0.05)
    good = (np.ones((30, 40), bool), np.zeros((30, 40, 3), np.uint8), np.ones((30, 40)))
    with pytest.raises(ValueError, match='must match'):
        ground.add_frame(good[0][:-1], good[1], good[2], camera, np.eye(4))
    with pytest.raises(ValueError, match='must match'):
        ground.add_frame(good[0], good[1][..., :1], good[2], camera, np.eye(4))
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match='finite'):
        ground.add_frame(*good, camera, bad)
    with pytest.raises(ValueError, match='max_depth'):
        dataclasses.replace(GroundMapConfig(), max_depth=0.05).validate()


def test_coverage_is_free_where_seen_unknown_elsewhere():
    camera = PinholeCamera(1, 1, 100.0, 100.0, 0.0, 0.0)
    ground = GroundMap.like(OccupancyMap(np.zeros((10, 12), np.int8), 0.1, (1.0, 2.0, 0.0)))
    ground.add_frame(np.ones((1, 1), bool), np.full((1, 1, 3), 9, np.uint8), np.ones((1, 1)), camera,
                     looking_down(1.25, 2.95, 1.0))
    cov = ground.coverage()
    assert cov.resolution == 0.1 and cov.origin == (1.0, 2.0, 0.0) and cov.data.shape == (10, 12)
    assert cov.data[9, 2] == FREE and np.sum(cov.data == FREE) == 1 and np.sum(cov.data == UNKNOWN) == 119


def test_regrid_keeps_colours_where_cells_line_up():
    camera = PinholeCamera(1, 1, 100.0, 100.0, 0.0, 0.0)
    ground = GroundMap(10, 10, 0.1, (0.0, 0.0, 0.0))
    ground.add_frame(np.ones((1, 1), bool), np.full((1, 1, 3), 77, np.uint8), np.ones((1, 1)), camera,
                     looking_down(0.55, 0.35, 1.0))
    bigger = ground.regrid(OccupancyMap(np.zeros((20, 20), np.int8), 0.1, (-0.5, -0.2, 0.0)))
    assert bigger.seen.sum() == 1 and bigger.seen[5, 10]
    np.testing.assert_array_equal(bigger.colour()[5, 10], [77, 77, 77])
    other = ground.regrid(OccupancyMap(np.zeros((20, 20), np.int8), 0.05, (0.0, 0.0, 0.0)))
    assert other.seen.sum() == 0


def test_regrid_of_a_turned_map_shifts_along_its_own_axes():
    camera = PinholeCamera(1, 1, 100.0, 100.0, 0.0, 0.0)
    ground = GroundMap(10, 10, 0.1, (1.0, 0.0, math.pi / 2))       # cell (i, j) centre: (1 - (j + .5) 0.1, (i + .5) 0.1)
    ground.add_frame(np.ones((1, 1), bool), np.full((1, 1, 3), 55, np.uint8), np.ones((1, 1)), camera,
                     looking_down(0.45, 0.35, 1.0))
    assert ground.seen[5, 3]
    grown = ground.regrid(OccupancyMap(np.zeros((20, 20), np.int8), 0.1, (1.3, -0.2, math.pi / 2)))  # 2, 3 cells
    assert grown.seen.sum() == 1 and grown.seen[8, 5]
    np.testing.assert_array_equal(grown.colour()[8, 5], [55, 55, 55])


def test_save_round_trip_and_failed_save_leaves_old_files(tmp_path, monkeypatch):
    rng = seeded_rng(5)
    texture = random_texture(rng, shape=(20, 30))
    camera = PinholeCamera.from_fov(40, 30, math.radians(60))
    ground = GroundMap(texture.width, texture.height, texture.resolution, texture.origin)
    t = looking_down(-1.0, -1.0, 0.4)
    depth, rgb = synthetic_frame(texture, camera, t)
    ground.add_frame(np.ones(depth.shape, bool), rgb, depth, camera, t)
    path = ground.save(str(tmp_path / 'g'))
    back = load_floor_texture(path)
    np.testing.assert_array_equal(back.valid, ground.seen)
    np.testing.assert_array_equal(back.image[back.valid], ground.colour()[ground.seen])
    assert back.origin == texture.origin and back.resolution == texture.resolution
    before = {p: (tmp_path / p).read_bytes() for p in ('g.png', 'g.yaml')}

    def broken_fsync(fd):
        raise OSError(28, 'No space left on device')

    monkeypatch.setattr(map_io.os, 'fsync', broken_fsync)
    t2 = looking_down(0.0, 0.0, 0.5)
    depth, rgb = synthetic_frame(texture, camera, t2)
    ground.add_frame(np.ones(depth.shape, bool), rgb, depth, camera, t2)
    with pytest.raises(OSError):
        ground.save(str(tmp_path / 'g'))
    assert sorted(os.listdir(tmp_path)) == ['g.png', 'g.yaml']  # no temporary files left
    for p, content in before.items():
        assert (tmp_path / p).read_bytes() == content
