"""Loop closure: scan-to-submap search finds a distinctive place and refuses an aliased one (synthetic scans)."""
import numpy as np

from project4.geometry import compose, ray_segment_ranges
from project4.mapping.loop_closure import LoopCloser, hit_grid, rejection, search_submap
from project4.mapping.scan_correlation import DistanceField, scan_normals
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng

ANGLES = np.linspace(-np.pi, np.pi, 720, endpoint=False)


def cast(pose, segments, max_range=15.0, rng=None, noise=0.0):
    """Hit points (B, 2) in the robot frame of a 360-degree scan from pose (3,) against segments (S, 4)."""
    r = ray_segment_ranges(pose[:2], ANGLES + pose[2], segments)
    if rng is not None:
        r = r + rng.normal(0.0, noise, r.size)
    ok = r < max_range
    return np.stack([r[ok] * np.cos(ANGLES[ok]), r[ok] * np.sin(ANGLES[ok])], axis=1)


def box(x0, y0, x1, y1):
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=float)


def match_against(segments, true_pose, guess, config, seed):
    rng = seeded_rng(seed)
    old_poses = np.array([true_pose + [-1.0, 0.2, 0.1], true_pose + [0.8, -0.3, -0.2]])
    old_scans = [cast(p, segments, rng=rng, noise=0.01) for p in old_poses]
    grid = hit_grid(old_poses, old_scans, config.delta, config.lo_occ)
    coarse = DistanceField(grid, config.loop_coarse_cap)
    fine = DistanceField(grid, (config.kernelSize + 1) * config.delta)
    scan = cast(true_pose, segments, rng=rng, noise=0.01)
    return search_submap(coarse, fine, guess, scan, scan_normals(scan), 2.5, 0.2, 0.05,
                         config.loop_inlier_distance)


def test_distinctive_room_is_found_and_accepted():
    # an irregular room: an L of walls plus two boxes
    segments = np.vstack([box(-6, -4, 7, 5), box(-2, 1, -1, 2.5), box(3, -3, 4.5, -2),
                          [[1.0, 5.0, 1.0, 2.0]], [[-6.0, -1.0, -3.0, -1.0]]])
    config = SlamConfig()
    truth = np.array([0.5, -0.5, 0.3])
    guess = compose(truth, np.array([0.45, -0.35, 0.08]))           # a drifted estimate
    m = match_against(segments, truth, guess, config, seed=3)
    assert np.hypot(*(m.pose[:2] - truth[:2])) < 0.03
    assert abs(m.pose[2] - truth[2]) < 0.005
    assert m.inliers > 0.9 and m.alias < 0.7          # unique: elsewhere at most ~half as many inliers
    assert rejection(m, config) is None


def test_aliased_corridor_is_rejected():
    # a long corridor whose side walls have doorways (gaps) every 2 m: the scan fits shifted by 2 m as well
    walls = []
    for y in (-1.0, 1.0):
        for x in np.arange(-30.0, 30.0, 2.0):
            walls.append([x, y, x + 1.4, y])                        # 1.4 m of wall, 0.6 m door
    segments = np.array(walls)
    config = SlamConfig()
    truth = np.array([0.3, 0.1, 0.0])
    guess = compose(truth, np.array([0.6, 0.1, 0.03]))
    m = match_against(segments, truth, guess, config, seed=4)
    assert rejection(m, config) is not None
    # ... as a place 2 m away fits about as well as the true one, and along the corridor little pins the pose
    assert m.alias > 0.95
    assert m.min_eigenvalue < config.loop_min_eigenvalue


def _closer_on_a_circle(n, config, radius=8.0):
    """A LoopCloser with n keyframes ~1 m apart on a circle (the last one back near the first), each with a
    small scan of 12 points."""
    closer = LoopCloser(config)
    pts = np.stack([np.cos(np.linspace(0, 6, 12)), np.sin(np.linspace(0, 6, 12))], axis=1) * 2.0
    for k in range(n):
        a = 2 * np.pi * k / n
        closer.add_keyframe((radius * np.cos(a), radius * np.sin(a), a + np.pi / 2), float(k), pts,
                            np.ones(12, bool), pts, pts / 2.0, np.zeros((3, 3)), (0.1, 0.1, 0.01))
    return closer


def test_graph_travel_takes_loop_edges_as_shortcuts():
    closer = _closer_on_a_circle(50, SlamConfig(loop_closure=True))
    step = closer.travel[1]
    np.testing.assert_allclose(closer.graph_travel(49)[[0, 10, 49]], np.array([49, 39, 0]) * step)
    closer.graph.add_edge(5, 45, np.zeros(3), np.eye(3), robust=True)
    d = closer.graph_travel(49)
    np.testing.assert_allclose(d[[5, 0, 25]], np.array([4, 9, 24]) * step, atol=1e-6)
    assert np.isinf(closer.graph_travel(49, limit=3.0 * step)[5])


def test_candidate_beyond_graph_travel_is_not_tried():
    """Back at the start after 49 m: the start is 49 m away through the graph, beyond a 30 m limit."""
    config = SlamConfig(loop_closure=True, loop_min_travel=20.0, loop_max_graph_travel=30.0)
    closer = _closer_on_a_circle(50, config)
    assert closer.try_close() is None
    assert closer.rejected['far'] == 1 and closer.attempts == 1
