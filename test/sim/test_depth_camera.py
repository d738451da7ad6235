"""The simulated depth camera: known-answer geometry, labels, range limits, noise and the simulator's schedule."""
import dataclasses
import math

import numpy as np
import pytest

from project4.maps import OccupancyMap
from project4.maps.drawing import Rect, blank_map, paint, rectangle_mask
from project4.maps.floor_texture import FloorTexture, draw_floor_texture, load_floor_texture, save_floor_texture
from project4.maps.occupancy import FREE, OCCUPIED
from project4.sim.config import SimulatorConfig
from project4.sim.depth_camera import (LABEL_FLOOR, LABEL_NONE, LABEL_WALL, DepthCamera, DepthCameraConfig,
                                       resolve_floor_texture)
from project4.sim.lidar import RayCaster
from project4.testing import seeded_rng

WALL_X = 4.0  # [m] face of the test world's wall, seen from the camera at x ~ 0


def world(wall_x=WALL_X):
    """A 20 m x 20 m free room (centre (0, 0)) with a thick wall whose face is the plane x = wall_x."""
    grid = blank_map(-10.0, -10.0, 400, 400, 0.05, fill=FREE)
    return paint(grid, rectangle_mask(grid, [Rect.from_bounds(wall_x, 9.0, -9.0, 9.0)]), OCCUPIED)


def camera(config=DepthCameraConfig(), grid=None):
    grid = world() if grid is None else grid
    return DepthCamera(config, RayCaster.from_map(grid), draw_floor_texture(grid)), grid


def base_pose_for_camera_at(x, y, yaw, config=DepthCameraConfig()):
    """The base_link pose that puts the camera at (x, y) with heading yaw."""
    return np.array([x - config.camera_x * math.cos(yaw), y - config.camera_x * math.sin(yaw), yaw])


def world_points(cam, frame, depth=None):
    """(H, W, 3) world points of a frame's pixels (floor z = 0)."""
    depth = frame.depth if depth is None else depth
    p = cam.camera.backproject(depth)
    x, y, yaw = frame.base_pose
    t = np.eye(4)
    t[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    t[:2, 3] = (x, y)
    t = t @ cam.config.optical_to_base()
    return p @ t[:3, :3].T + t[:3, 3]


def test_floor_pixel_depth_is_the_closed_form():
    config = DepthCameraConfig()
    cam, _ = camera(config)
    frame = cam.render(base_pose_for_camera_at(0.0, 0.0, math.pi), None, noise=False)  # facing away from the wall
    k = config.intrinsics()
    v = np.arange(config.height)
    b = (v - k.cy) / k.fy
    p = config.camera_pitch
    expected = config.camera_z / (math.sin(p) + math.cos(p) * b)  # depth of a ray pitched down by p + atan(b)
    expected[(expected <= 0) | (expected > config.max_depth)] = np.nan
    for u in (0, config.width // 2, config.width - 1):  # the floor's depth does not depend on the column
        got = frame.depth[:, u].astype(float)
        floor = frame.labels[:, u] == LABEL_FLOOR
        assert floor.sum() > 0.5 * config.height
        np.testing.assert_allclose(got[floor], expected[floor], rtol=1e-5)
        assert np.all(np.isnan(expected[~floor]) | (expected[~floor] > config.max_depth - 1e-3))
    points = world_points(cam, frame)
    assert np.abs(points[frame.labels == LABEL_FLOOR][:, 2]).max() < 1e-4  # every floor point on z = 0


@pytest.mark.parametrize('yaw', [0.0, 0.45, -0.3])
def test_wall_pixels_lie_on_the_wall_plane(yaw):
    config = DepthCameraConfig()
    cam, _ = camera(config)
    frame = cam.render(base_pose_for_camera_at(0.0, 0.3, yaw), None, noise=False)
    wall = frame.labels == LABEL_WALL
    assert wall.sum() > 1000
    points = world_points(cam, frame)[wall]
    np.testing.assert_allclose(points[:, 0], WALL_X, atol=1e-4)  # exact for a straight wall at any incidence
    assert points[:, 2].min() > -1e-4 and points[:, 2].max() < config.wall_height + 1e-4


def test_labels_floor_wall_and_over_the_wall_top():
    config = DepthCameraConfig()
    cam, _ = camera(config)
    frame = cam.render(base_pose_for_camera_at(0.0, 0.0, 0.0), None, noise=False)
    u = config.width // 2
    col = frame.labels[:, u]
    # top rows look up past the wall top (0.38 m above the camera at 4 m is 5.4 deg; the top row 20 deg)
    assert col[0] == LABEL_NONE and np.isnan(frame.depth[0, u])
    k = config.intrinsics()
    p = config.camera_pitch
    elevation = -(p + np.arctan((np.arange(config.height) - k.cy) / k.fy))  # of the centre column's rays
    with np.errstate(divide='ignore'):
        floor_distance = np.where(elevation < 0, config.camera_z / np.tan(-elevation), np.inf)
    wall_height_seen = config.camera_z + WALL_X * np.tan(elevation)
    expected = np.where(floor_distance < WALL_X, LABEL_FLOOR,
                        np.where(wall_height_seen <= config.wall_height, LABEL_WALL, LABEL_NONE))
    clear = np.abs(floor_distance - WALL_X) > 0.05  # rows not at the floor-wall seam
    np.testing.assert_array_equal(col[clear], expected[clear])
    assert set(np.unique(col)) == {LABEL_NONE, LABEL_FLOOR, LABEL_WALL}
    assert np.all(np.isfinite(frame.depth[frame.labels != LABEL_NONE]))


def test_nothing_beyond_max_depth():
    config = dataclasses.replace(DepthCameraConfig(), max_depth=3.0)
    cam, _ = camera(config)
    frame = cam.render(base_pose_for_camera_at(0.0, 0.0, 0.0), None, noise=False)
    assert np.nanmax(frame.depth) <= 3.0
    assert not np.any(frame.labels == LABEL_WALL)  # the wall at 4 m is out of range
    none = frame.labels == LABEL_NONE
    assert np.all(np.isnan(frame.depth[none])) and np.all(np.isfinite(frame.depth[~none]))
    # the colour image still shows the wall there
    assert np.any(np.all(frame.rgb[none] != np.asarray(config.sky_color, np.uint8), axis=1))


def test_noise_std_grows_with_depth_squared_and_dropouts_match():
    config = dataclasses.replace(DepthCameraConfig(), depth_noise_coefficient=0.004, dropout_probability=0.02)
    cam, _ = camera(config)
    pose = base_pose_for_camera_at(0.0, 0.0, math.pi)
    exact = cam.render(pose, None, noise=False).depth.astype(float)
    rng = seeded_rng(11)
    noisy = np.stack([cam.render(pose, rng).depth for _ in range(12)]).astype(float)
    valid = np.isfinite(exact)
    dropped = np.isnan(noisy[:, valid])
    assert 0.015 < dropped.mean() < 0.025
    residual = noisy - exact
    stds = []
    for lo, hi in ((0.5, 0.8), (2.0, 3.0)):
        band = valid & (exact >= lo) & (exact < hi)
        r = residual[:, band]
        z = np.broadcast_to(exact[band], r.shape)
        keep = np.isfinite(r)
        normalised = r[keep] / z[keep] ** 2  # N(0, coefficient) if sigma = coefficient * z^2
        assert keep.sum() > 5000
        assert abs(normalised.std() / config.depth_noise_coefficient - 1.0) < 0.1
        assert abs(normalised.mean()) < 0.1 * config.depth_noise_coefficient
        stds.append(r[keep].std())
    assert stds[1] > 8.0 * stds[0]  # depth ratio ~ 4 -> std ratio ~ 16


def test_colour_is_the_texture_under_floor_pixels_and_the_wall_colour_on_walls():
    config = DepthCameraConfig()
    cam, grid = camera(config)
    frame = cam.render(base_pose_for_camera_at(0.0, 0.0, 0.2), None, noise=False)
    floor = frame.labels == LABEL_FLOOR
    points = world_points(cam, frame)[floor]
    expected = cam.texture.colour_at(points[:, 0], points[:, 1])
    same = np.all(frame.rgb[floor] == expected, axis=1)
    assert same.mean() > 0.99  # all but points within rounding of a cell edge
    wall_rgb = frame.rgb[frame.labels == LABEL_WALL].astype(float)
    hue = wall_rgb / wall_rgb.sum(axis=1, keepdims=True)
    want = np.asarray(config.wall_color, float)
    np.testing.assert_allclose(hue, np.broadcast_to(want / want.sum(), hue.shape), atol=0.02)


def test_camera_inside_a_wall_sees_nothing():
    cam, _ = camera()
    frame = cam.render(base_pose_for_camera_at(5.0, 0.0, 0.0), seeded_rng(1))
    assert np.all(np.isnan(frame.depth)) and not np.any(frame.labels == LABEL_WALL)


@pytest.mark.parametrize('field, value', [('width', 0), ('max_depth', 0.05), ('dropout_probability', 1.5),
                                          ('camera_z', 0.6), ('wall_color', (1, 2)), ('horizontal_fov', 3.5)])
def test_bad_config_names_the_parameter(field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(DepthCameraConfig(), **{field: value}).validate()


def test_simulator_renders_at_the_camera_rate():
    from project4.sim.simulator import CameraReading, Simulator
    grid = world()
    sim = Simulator(dataclasses.replace(SimulatorConfig(), initial_pose_x=0.0, initial_pose_y=0.0, num_beams=9),
                    grid, seeded_rng(2), camera_config=DepthCameraConfig())
    frames = [e for e in sim.advance(1.0) if isinstance(e, CameraReading)]
    assert len(frames) == 15
    assert frames[0].frame.depth.shape == (240, 320) and frames[0].frame.rgb.shape == (240, 320, 3)


def test_floor_texture_round_trip_and_resolution(tmp_path):
    grid = OccupancyMap(np.zeros((30, 40), np.int8), 0.05, (1.0, -2.0, 0.0))
    line = np.array([[1.2, -1.5], [2.8, -1.5]])
    texture = draw_floor_texture(grid, [line], tile_size=0.25)
    path = save_floor_texture(texture, str(tmp_path / 'floor'))
    back = load_floor_texture(path)
    np.testing.assert_array_equal(back.image, texture.image)
    assert back.resolution == texture.resolution and back.origin == texture.origin and back.valid.all()
    # the painted line's cells: row j = floor((-1.5 + 2.0) / 0.05) = 10
    assert np.all(back.image[10, 5:35] == np.array([235, 235, 225], np.uint8))
    # a map YAML naming it, and one naming none
    (tmp_path / 'm.yaml').write_text('image: m.pgm\nresolution: 0.05\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n'
                                     'occupied_thresh: 0.65\nfree_thresh: 0.196\nfloor_texture: floor.yaml\n')
    np.testing.assert_array_equal(resolve_floor_texture('', str(tmp_path / 'm.yaml'), grid).image, texture.image)
    (tmp_path / 'n.yaml').write_text('image: m.pgm\nresolution: 0.05\norigin: [1.0, -2.0, 0.0]\nnegate: 0\n'
                                     'occupied_thresh: 0.65\nfree_thresh: 0.196\n')
    plain = resolve_floor_texture('', str(tmp_path / 'n.yaml'), grid)
    assert isinstance(plain, FloorTexture) and plain.image.shape == (30, 40, 3)
