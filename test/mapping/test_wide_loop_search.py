"""The wide loop-closure search: branch and bound over max-pooled grids finds a pose metres off, equals brute force,
and its alias test flags a repeated corridor; a LoopCloser closes a loop that came back 3 m off (synthetic scans)."""
import numpy as np
import pytest

from project4.geometry import compose, ray_segment_ranges, relative
from project4.mapping import wide_search as ws
from project4.mapping.loop_closure import LoopCloser
from project4.mapping.scan_correlation import scan_normals
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng

ANGLES = np.linspace(-np.pi, np.pi, 360, endpoint=False)


def cast(pose, segments, rng, noise=0.01, max_range=20.0):
    """Hit points (B, 2) in the robot frame of a 360-beam scan from pose (3,) against segments (S, 4) [m]."""
    r = ray_segment_ranges(pose[:2], ANGLES + pose[2], segments)
    r = r + rng.normal(0.0, noise, r.size)
    ok = r < max_range
    return np.stack([r[ok] * np.cos(ANGLES[ok]), r[ok] * np.sin(ANGLES[ok])], axis=1)


def box(x0, y0, x1, y1):
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=float)


ROOM = np.vstack([box(-12, -8, 14, 9), box(-2, 1, -1, 2.5), box(3, -3, 4.5, -2), box(-8, 4, -6, 7),
                  [[1.0, 9.0, 1.0, 5.0], [-12.0, -1.0, -7.0, -1.0], [8.0, -8.0, 10.0, -4.0]]])


def world(pose, pts):
    return compose(np.asarray(pose, float), np.column_stack([pts, np.zeros(len(pts))]))[:, :2]


def test_wide_search_finds_a_pose_metres_and_degrees_off():
    rng = seeded_rng(1)
    truth = np.array([0.5, -0.5, 0.3])
    hits = np.concatenate([world(p, cast(p, ROOM, rng)) for p in (truth + [-1.0, 0.2, 0.1], truth + [0.8, -0.3, -0.2])])
    scan = cast(truth, ROOM, rng)[::2]
    guess = compose(truth, np.array([6.0, -4.0, np.radians(6.0)]))      # a big loop's drift
    m = ws.wide_search(hits, guess, scan, 10.0, np.radians(10.0))
    assert np.hypot(*(m.pose[:2] - truth[:2])) < 0.1 and abs(m.pose[2] - truth[2]) < np.radians(0.5)
    assert m.exact and m.score > 0.7
    assert m.runner_up < 0.7 * m.score                              # a distinctive place: nothing else near as good
    assert np.hypot(*(m.runner_up_pose[:2] - m.pose[:2])) > 1.0
    # pruning: far fewer blocks scored than the window's poses (~200 x 200 x 60)
    assert m.nodes < 0.02 * 201 * 201 * 60


def test_branch_and_bound_equals_brute_force():
    """The best pose and the runner-up over the discretized window are those of scoring every pose."""
    rng = seeded_rng(2)
    truth = np.array([-3.0, 2.0, -0.4])
    hits = world(truth + [0.5, 0.5, 0.05], cast(truth + [0.5, 0.5, 0.05], ROOM, rng))
    scan = cast(truth, ROOM, rng, noise=0.05)[::3]
    guess = compose(truth, np.array([0.7, 0.4, -0.05]))
    res, window, angle, alias = 0.1, 1.0, 0.06, 0.5
    m = ws.wide_search(hits, guess, scan, window, angle, res, 0.1, alias, alias_floor=0.0)
    n = int(np.ceil(window / res))
    pyramid = ws.LikelihoodPyramid(hits, res, 0.1, 0)
    step = res / np.hypot(scan[:, 0], scan[:, 1]).max()
    yaws = np.arange(-int(np.ceil(angle / step)), int(np.ceil(angle / step)) + 1) * step
    cells = ws.rotated_cells(pyramid, guess, scan, yaws)
    off = np.arange(-n, n + 1)
    ga, gi, gj = np.meshgrid(np.arange(yaws.size), off, off, indexing='ij')
    nodes = np.stack([ga.ravel(), gi.ravel(), gj.ravel()], axis=1)
    scores = pyramid.lookup(0, cells[nodes[:, 0]] + nodes[:, None, 1:]).mean(axis=1)
    assert abs(scores.max() - m.score) < 1e-6
    far = np.hypot(nodes[:, 1] - nodes[int(np.argmax(scores)), 1], nodes[:, 2] - nodes[int(np.argmax(scores)), 2]) \
        > alias / res
    assert abs(scores[far].max() - m.runner_up) < 1e-6


def test_alias_test_flags_a_repeated_corridor():
    """A corridor with a doorway every 2 m in both side walls: the scan fits slid by 2 m about as well."""
    rng = seeded_rng(3)
    walls = np.array([[x, y, x + 1.4, y] for y in (-1.0, 1.0) for x in np.arange(-30.0, 30.0, 2.0)])
    truth = np.array([0.3, 0.1, 0.0])
    hits = np.concatenate([world(p, cast(p, walls, rng)) for p in (truth + [-1.0, 0.2, 0.05], truth + [0.8, -0.3, -0.05])])
    scan = cast(truth, walls, rng)
    m = ws.wide_search(hits, compose(truth, np.array([3.0, 0.2, 0.05])), scan, 6.0, np.radians(8.0))
    assert m.runner_up > 0.9 * m.score                              # rejected at loop_wide_alias_ratio 0.8
    slid = m.runner_up_pose - m.pose
    assert abs(abs(slid[0]) - 2.0) < 0.25 and abs(slid[1]) < 0.2      # ... by the doorways' period along it


def test_loop_closer_closes_a_loop_that_came_back_metres_off():
    """A 56 m loop in a room whose estimate drifted 3 m and 4 deg by the time it is back at the start: beyond the
    2.5 m window of the ordinary search; the wide one finds the start, and the optimized loop is consistent."""
    rng = seeded_rng(4)
    corners = np.array([[-8.0, -5.0], [10.0, -5.0], [10.0, 5.0], [-8.0, 5.0], [-8.0, -5.0]])
    xy = np.concatenate([np.linspace(a, b, int(np.hypot(*(b - a))), endpoint=False) for a, b in zip(corners, corners[1:])])
    xy = np.vstack([xy, [[-8.0, -4.0], [-7.0, -5.0]]])               # back past the start
    heading = np.arctan2(*np.diff(np.vstack([xy, xy[-1:] + [1.0, 0.0]]), axis=0)[:, ::-1].T)
    truth = np.column_stack([xy, heading])
    k = np.clip(np.arange(len(truth))[:, None] / len(truth) - 0.3, 0.0, None) / 0.7
    est = truth + k * np.array([2.5, -1.8, np.radians(4.0)])          # drift growing after the first 17 m
    config = SlamConfig(loop_closure=True, loop_wide_growth=0.08, loop_min_travel=20.0, loop_max_graph_travel=40.0)
    closer = LoopCloser(config)
    for i, (t, e) in enumerate(zip(truth, est)):
        pts = cast(t, ROOM, rng)
        closer.add_keyframe(e, float(i), pts, np.ones(len(pts), bool), pts[::2], scan_normals(pts[::2]),
                            np.zeros((3, 3)), (0.1, 0.1, 0.01))
    closure = closer.try_close()
    assert closure is not None and closure.wide and closer.wide_attempts == 1
    after = closer.poses
    before = relative(est[closure.anchor], est[-1]) - relative(truth[closure.anchor], truth[-1])
    error = relative(after[closure.anchor], after[-1]) - relative(truth[closure.anchor], truth[-1])
    found = relative(est[closure.anchor], closure.match.pose) - relative(truth[closure.anchor], truth[-1])
    assert np.hypot(*before[:2]) > 2.5
    assert np.hypot(*found[:2]) < 0.05 and abs(found[2]) < np.radians(0.5)      # the match itself
    assert np.hypot(*error[:2]) < 0.1 and abs(error[2]) < np.radians(1.0)


@pytest.mark.parametrize('field,value', [('loop_wide_growth', -0.01), ('loop_wide_alias_ratio', 1.5),
                                         ('loop_wide_resolution', 0.0), ('loop_wide_max_window', -1.0)])
def test_wide_config_validate_names_the_parameter(field, value):
    with pytest.raises(ValueError, match=field):
        SlamConfig(**{field: value}).validate()


def test_wide_config_refuses_a_wide_window_below_the_narrow_one():
    with pytest.raises(ValueError, match='loop_wide_max_window'):
        SlamConfig(loop_wide_growth=0.05, loop_wide_max_window=2.0, loop_max_window=2.5).validate()
    with pytest.raises(ValueError, match='loop_wide_max_angle'):
        SlamConfig(loop_wide_max_angle=4.0).validate()
    SlamConfig(loop_wide_growth=0.0, loop_wide_max_window=2.0, loop_max_window=2.5).validate()   # off: not checked


def test_wide_search_rejects_empty_input():
    with pytest.raises(ValueError, match='scan point'):
        ws.wide_search(np.ones((5, 2)), np.zeros(3), np.zeros((0, 2)), 1.0, 0.1)
    with pytest.raises(ValueError, match='hit'):
        ws.wide_search(np.zeros((0, 2)), np.zeros(3), np.ones((5, 2)), 1.0, 0.1)
