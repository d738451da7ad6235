"""The course track drawn from its world geometry: against the course's SLAM map and the files in maps/."""
import os

import numpy as np
import pytest
from scipy import ndimage

from project4.maps import course_track, distance_to_obstacles, load_map
from project4.maps.track_io import read_start_pose
from data_paths import SHARED_DATA, missing_reason

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
COURSE_YAML = os.path.join(SHARED_DATA, 'course', 'mymap.yaml')


@pytest.fixture(scope='module')
def drawn():
    return course_track.course_map()


def cell_value(m, x, y):
    i, j = m.world_to_cell(x, y)
    return int(m.data[j, i])


def test_geometry_of_the_drawn_map(drawn):
    assert (drawn.width, drawn.height) == (179, 540)
    assert drawn.resolution == 0.05
    assert drawn.origin == (-4.5, -13.5, 0.0)
    assert set(np.unique(drawn.data).tolist()) == {0, 100}


def test_known_cells(drawn):
    assert cell_value(drawn, *course_track.COURSE_START[:2]) == 0
    assert cell_value(drawn, 0.0, 0.0) == 100  # the filled island
    assert cell_value(drawn, 0.28, -12.15) == 100  # the free-standing box
    assert cell_value(drawn, 0.28, -12.45) == 0  # ... with free space below it
    assert cell_value(drawn, 0.28, -11.85) == 0  # ... and above it
    assert cell_value(drawn, -2.75, -7.84) == 100 and cell_value(drawn, -3.0, -7.84) == 0
    for x in (-4.45, -2.5, 2.5, 4.42):
        assert cell_value(drawn, x, 0.3) == 100, x
    # side corridors: 1.8 m (36 cells) free between the walls at y = 0.3, 1.5 m beside a box
    j = drawn.world_to_cell(0, 0.3)[1]
    assert drawn.free[j, :90].sum() == 36
    j = drawn.world_to_cell(0, -7.84)[1]
    assert drawn.free[j, :90].sum() == 30
    # end straights: 2.8 m deep (56 cells) at x = -1.5
    i = drawn.world_to_cell(-1.5, 0)[0]
    assert drawn.free[:, i].sum() == 2 * 56


def test_hollow_island_option():
    hollow = course_track.course_map(fill_island=False)
    assert cell_value(hollow, 0.0, 0.0) == 0
    assert cell_value(hollow, -2.5, 0.0) == 100


def test_drawn_map_agrees_with_the_course_slam_map(drawn):
    if not os.path.isfile(COURSE_YAML):
        pytest.skip(missing_reason(COURSE_YAML))
    slam = load_map(COURSE_YAML)
    assert slam.data.shape == drawn.data.shape and slam.origin == drawn.origin
    to_slam = ndimage.distance_transform_edt(~slam.occupied)
    to_drawn = ndimage.distance_transform_edt(~drawn.occupied)
    # every drawn wall cell is within 2 cells of a SLAM wall cell ...
    assert to_slam[drawn.occupied].max() <= 2.0
    # ... and nearly every SLAM wall cell within 2 cells of a drawn one (SLAM blur reaches 3.6 cells)
    assert np.mean(to_drawn[slam.occupied] <= 2.0) > 0.995
    assert np.percentile(to_drawn[slam.occupied], 99.9) <= 3.0
    assert np.mean(drawn.occupied == slam.occupied) > 0.97


def test_files_in_maps_are_the_drawn_map(drawn):
    m = load_map(os.path.join(ROOT, 'maps', 'mymap.yaml'))
    np.testing.assert_array_equal(m.data, drawn.data)
    assert m.resolution == drawn.resolution and m.origin == drawn.origin
    np.testing.assert_allclose(read_start_pose(os.path.join(ROOT, 'maps', 'mymap.yaml')), course_track.COURSE_START)


def test_centerline_is_a_closed_clockwise_loop_with_clearance(drawn):
    line = course_track.centerline(0.1)
    assert line.ndim == 2 and line.shape[1] == 2
    closed = np.vstack([line, line[:1]])
    steps = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    np.testing.assert_allclose(steps, 0.1, atol=0.01)  # even spacing, including the closing step
    assert 58.0 < steps.sum() < 62.0
    x, y = line[:, 0], line[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < -150  # clockwise, encloses the island
    assert np.hypot(x[0] - course_track.COURSE_START[0], y[0] - course_track.COURSE_START[1]) < 0.3
    # it starts heading roughly +x (the start pose's yaw 0) and then goes along the top straight
    heading = np.arctan2(y[5] - y[0], x[5] - x[0])
    assert abs(heading) < np.pi / 3
    dist = distance_to_obstacles(drawn)
    i, j = drawn.world_to_cell(x, y)
    assert dist[j, i].min() >= 0.55
    # visits the four straights
    assert x.max() > 3.4 and x.min() < -3.4 and y.max() > 11.9 and y.min() < -11.2


def test_centerline_spacing_is_respected_and_validated():
    assert len(course_track.centerline(0.5)) == pytest.approx(len(course_track.centerline(0.1)) / 5, abs=2)
    with pytest.raises(ValueError, match='spacing'):
        course_track.centerline(0.0)


def test_rounded_loop_square():
    # a 4 m square with 1 m fillets: length 4 * (4 - 2) + 2 pi = 14.283 m; every point 1 m or more from the centre
    loop = course_track.rounded_loop([[0, 0], [0, 4], [4, 4], [4, 0]], 1.0, 0.01)
    length = np.linalg.norm(np.diff(np.vstack([loop, loop[:1]]), axis=0), axis=1).sum()
    assert length == pytest.approx(8 + 2 * np.pi, abs=0.02)
    r = np.hypot(loop[:, 0] - 2, loop[:, 1] - 2)
    assert r.min() == pytest.approx(2.0, abs=0.01)  # the straights' midpoints
    assert r.max() == pytest.approx(np.hypot(1, 1) + 1, abs=0.01)  # the fillets' apexes
