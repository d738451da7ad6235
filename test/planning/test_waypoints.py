"""set_waypoints: order, direction, clearance, and clear errors, on several maps."""
import numpy as np
import pytest

from project4.planning.waypoints import WaypointError, clearance_map, set_waypoints
from planning_helpers import ring_track, signed_area, winds_around


def _check(rot, wp, start, inside_point, clockwise, min_clear=0.3):
    pts = wp.points
    np.testing.assert_allclose(pts[0], start)
    np.testing.assert_allclose(pts[-1], start)
    assert len(pts) >= 5
    # driving order: arc-length positions of the waypoints along the loop increase
    idx = [int(np.argmin(np.hypot(*(wp.loop - p[:2]).T))) for p in pts[1:-1]]
    assert np.all(np.diff(idx) > 0)
    area = signed_area(wp.loop)
    assert (area < 0) == clockwise
    assert winds_around(wp.loop, inside_point)
    _, dist = clearance_map(rot)
    i, j = rot.world_to_index(pts[1:-1, 0], pts[1:-1, 1])
    assert dist[i, j].min() >= min_clear - rot.res


def test_course_map_clockwise(course_rot):
    start = np.array([-3.5, 12.0, 0.0])
    wp = set_waypoints(course_rot, start)
    _check(course_rot, wp, start, (0.0, 0.0), clockwise=True)
    assert 50.0 < wp.length < 70.0  # centre-line lap about 62 m; the loop cuts corners
    # waypoint 1 lies ahead along +x (the car faces +x)
    assert wp.points[1, 0] > -3.0


def test_course_map_reverse_heading_is_counterclockwise(course_rot):
    start = np.array([-3.5, 12.0, np.pi])
    wp = set_waypoints(course_rot, start)
    _check(course_rot, wp, start, (0.0, 0.0), clockwise=False)
    assert wp.points[1, 1] < 11.0  # heads down the left corridor first


@pytest.mark.parametrize('heading, clockwise', [(0.0, False), (np.pi, True)])
def test_ring_with_box_and_inner_wall(heading, clockwise):
    # corridor 2.5 m; a box leaves 0.9 m beside the outer wall and 1.0 m beside the island; a wall juts into
    # the island's side (the loop must still go around all of it)
    rot, grid = ring_track(box=(5.0, 0.9, 6.0, 1.5), inner_wall=(9.5, 5.0, 10.0, 6.0))
    x0, y0 = grid.origin[0], grid.origin[1]
    start = np.array([x0 + 0.5 + 4.0, y0 + 0.5 + 1.25, heading])
    wp = set_waypoints(rot, start)
    _check(rot, wp, start, (x0 + 0.5 + 6.0, y0 + 0.5 + 4.0), clockwise=clockwise)


def test_narrow_corridor():
    rot, grid = ring_track(outer=(10.0, 6.0), inner=(8.2, 4.2))  # 0.9 m corridors all around
    x0, y0 = grid.origin[0], grid.origin[1]
    start = np.array([x0 + 0.5 + 3.0, y0 + 0.5 + 0.45, 0.0])
    wp = set_waypoints(rot, start)
    _check(rot, wp, start, (x0 + 0.5 + 5.0, y0 + 0.5 + 3.0), clockwise=False, min_clear=0.3)


def test_room_has_no_loop(room_rot):
    with pytest.raises(WaypointError, match='no loop'):
        set_waypoints(room_rot, (0.0, 0.0, 0.0))


def test_start_on_obstacle_or_outside(course_rot):
    with pytest.raises(WaypointError, match='not on free space'):
        set_waypoints(course_rot, (0.0, 0.0, 0.0))  # inside the central block
    with pytest.raises(WaypointError, match='outside the map'):
        set_waypoints(course_rot, (30.0, 0.0, 0.0))


def test_open_area_without_obstacle_is_an_error():
    rot, grid = ring_track(outer=(6.0, 4.0), inner=(0.0, 0.0))
    with pytest.raises(WaypointError, match='no loop'):
        set_waypoints(rot, (grid.origin[0] + 3.5, grid.origin[1] + 2.5, 0.0))


def test_blocked_track_is_an_error_not_an_out_and_back_loop():
    # a wall closes the right corridor, joining the island to the outside; the only "island" left is a box in the
    # left corridor, and the only loop around it goes out along the bottom corridor and back the same way
    rot, grid = ring_track(box=(1.0, 3.5, 1.6, 4.5), inner_wall=(9.5, 3.5, 12.0, 4.0))
    start = (grid.origin[0] + 0.5 + 4.0, grid.origin[1] + 0.5 + 1.25, 0.0)
    with pytest.raises(WaypointError, match='out and back'):
        set_waypoints(rot, start)
