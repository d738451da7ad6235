"""Car-like RRT: arcs follow the bicycle model, respect alpha and the margin, and a seed reproduces a plan."""
import numpy as np
import pytest

from project4.planning.rrt import PlanningError, RRTConfig, RRTTree, arc_end, arc_points, plan_through
from project4.planning.waypoints import set_waypoints
from project4.testing import seeded_rng


def test_arc_end_matches_course_formula():
    L, d, alpha = 0.325, 1.3, 0.17
    x, y, th = 1.0, -2.0, 0.4
    R = L / np.tan(alpha)
    th2 = th + d * np.tan(alpha) / L
    expect = (x + R * (np.sin(th2) - np.sin(th)), y + R * (np.cos(th) - np.cos(th2)), th2)
    np.testing.assert_allclose(arc_end((x, y, th), d, alpha, L), expect, atol=1e-12)
    np.testing.assert_allclose(arc_end((x, y, th), d, 0.0, L), (x + d * np.cos(th), y + d * np.sin(th), th))


def _check_trajectory(rot, traj, cfg):
    assert np.all(np.abs(traj[1:, 4]) <= cfg.max_alpha + 1e-12)
    assert np.all((traj[1:, 3] > 0) & (traj[1:, 3] <= cfg.MaxStep + 1e-12))
    # each row is the bicycle arc from the previous row
    ends = arc_end(traj[:-1, :3], traj[1:, 3], traj[1:, 4], cfg.wheelbase)
    np.testing.assert_allclose(ends[:, :2], traj[1:, :2], atol=1e-9)
    # every arc, sampled finely, keeps the margin up to the planner's sampling: it checks points 0.75 cell
    # apart, so a corner of the margin-dilated map can reach less than half a cell into an arc
    inner = RRTTree(rot.dilated(cfg.margin - 1), rot.res, rot.map_origin_x, rot.map_origin_y, cfg)
    for prev, row in zip(traj[:-1], traj[1:]):
        pts = arc_points(prev[:3], row[3], row[4], cfg.wheelbase, 0.01)[0]
        assert not inner.blocked(pts).any()


def test_plan_course_segments(course_rot):
    cfg = RRTConfig()
    wp = set_waypoints(course_rot, (-3.5, 12.0, 0.0))
    coll = course_rot.dilated(cfg.margin)
    traj, times, tree = plan_through(coll, course_rot.res, course_rot.map_origin_x, course_rot.map_origin_y,
                                     wp.points, cfg, seeded_rng(0), guide=wp.loop)
    _check_trajectory(course_rot, traj, cfg)
    assert len(times) == len(wp.points) - 1
    assert np.hypot(*(traj[-1, :2] - wp.points[-1, :2])) <= cfg.goal_tolerance
    again, _, _ = plan_through(coll, course_rot.res, course_rot.map_origin_x, course_rot.map_origin_y,
                               wp.points, cfg, seeded_rng(0), guide=wp.loop)
    np.testing.assert_array_equal(traj, again)


def test_single_tree_backtracking(course_rot):
    cfg = RRTConfig()
    tree = RRTTree(course_rot.dilated(cfg.margin), course_rot.res, course_rot.map_origin_x,
                   course_rot.map_origin_y, cfg)
    assert tree.generate((-3.5, 12.0, 0.0), (1.0, 11.8), seeded_rng(1))
    back = tree.backtracking_traj()
    assert back[0]['x'] == pytest.approx(tree.states[tree.goal_index, 0])
    assert back[-1]['x'] == pytest.approx(-3.5) and back[-1]['d'] == 0.0
    _check_trajectory(course_rot, tree.trajectory(), cfg)
    assert tree.edges_world().shape == (len(tree.states) - 1, 2, 2)


def test_unreachable_goal_raises(course_rot):
    cfg = RRTConfig(K=50, retries=1)
    coll = course_rot.dilated(cfg.margin)
    with pytest.raises(PlanningError, match='RRT failed'):
        plan_through(coll, course_rot.res, course_rot.map_origin_x, course_rot.map_origin_y,
                     np.array([[-3.5, 12.0, 0.0], [0.0, 0.0, 0.0]]), cfg, seeded_rng(0))


def test_config_validation():
    with pytest.raises(ValueError, match='max_alpha'):
        RRTConfig(max_alpha=-0.1).validate()
    with pytest.raises(ValueError, match='goal_bias'):
        RRTConfig(goal_bias=0.7, guide_bias=0.5).validate()
