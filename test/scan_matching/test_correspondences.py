"""Scan points filtering, local line fits and correspondence search."""
import numpy as np

from project4.laser_scan import LaserScan
from project4.scan_matching.correspondences import build_reference, find_correspondences, fit_lines, scan_points
from project4.testing import seeded_rng


def test_scan_points_drop_nan_inf_and_out_of_range():
    ranges = np.array([1.0, np.nan, np.inf, -np.inf, 0.05, 10.0, 12.0, 2.0, -1.0])
    angles = np.linspace(-0.4, 0.4, len(ranges))
    pts, beams = scan_points(LaserScan.from_angles(ranges, angles, 0.1, 10.0))
    assert beams.tolist() == [0, 7]
    np.testing.assert_allclose(pts[1], [2.0 * np.cos(angles[7]), 2.0 * np.sin(angles[7])])


def test_noisy_wall_normal_and_projection():
    rng = seeded_rng(3)
    angles = np.linspace(-0.6, 0.6, 300)
    ranges = 2.0 / np.cos(angles) + rng.normal(0, 0.01, angles.shape)   # wall x = 2
    pts = np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])
    proj, normals, weights = fit_lines(pts, angles[1] - angles[0], 0.4, 0.25, 0.01)
    tilt = np.degrees(np.arcsin(np.abs(normals[:, 1])))
    assert np.median(tilt) < 1.0 and np.max(tilt) < 5.0
    assert np.std(proj[:, 0] - 2.0) < 0.004            # the projection averages the 1 cm noise away
    assert np.median(weights) > 0.8


def test_corner_points_take_the_line_of_their_own_side():
    # an L: wall y = 1 for x in [0, 1], then wall x = 1 for y in [1, 0] ... sampled in order
    a = np.column_stack([np.linspace(0.0, 1.0, 60), np.ones(60)])
    b = np.column_stack([np.ones(60), np.linspace(0.98, 0.0, 60)])
    pts = np.vstack([a, b])
    _, normals, weights = fit_lines(pts, 0.01, 0.4, 0.25, 0.01)
    assert abs(normals[57, 1]) > 0.99 and weights[57] > 0.9     # last points before the corner: y-wall
    assert abs(normals[62, 0]) > 0.99 and weights[62] > 0.9     # first points after it: x-wall


def _both_searches(angles, rng):
    """A wavy room scanned at `angles`, its noisy copy as the query: (query, projection pairs, k-d tree pairs)."""
    ranges = 3.0 + 0.5 * np.sin(3 * angles)
    pts = np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)])
    ref = build_reference(pts, np.arange(len(pts)), angles, window=6)
    query = pts + rng.normal(0, 0.01, pts.shape)
    return (query, find_correspondences(ref, query, 0.3, projection=True),
            find_correspondences(ref, query, 0.3, projection=False))


def test_projection_search_agrees_with_kd_tree():
    rng = seeded_rng(5)
    query, (qi_p, rj_p), (qi_k, rj_k) = _both_searches(np.linspace(-2.3, 2.3, 1081), rng)
    assert len(qi_p) > 0.95 * len(query)
    both = np.intersect1d(qi_p, qi_k)
    same = np.mean(rj_p[np.searchsorted(qi_p, both)] == rj_k[np.searchsorted(qi_k, both)])
    assert same > 0.9


def test_projection_search_on_full_circle_scans_from_any_angle_min():
    """A 360-degree lidar's scan may run 0 ... 2 pi, -pi ... pi or clockwise: the projection search finds
    the same pairs as the k-d tree, across the seam too."""
    rng = seeded_rng(6)
    for angle_min, increment in ((0.0, 2 * np.pi / 720), (-np.pi, 2 * np.pi / 720), (np.pi, -2 * np.pi / 720)):
        query, (qi_p, rj_p), (qi_k, rj_k) = _both_searches(angle_min + increment * np.arange(720), rng)
        assert len(qi_p) == len(qi_k) == len(query)
        assert np.mean(rj_p == rj_k) > 0.95


def test_projection_search_sends_a_point_behind_a_270_degree_scan_to_the_nearer_end():
    angles = np.linspace(-2.356, 2.356, 1081)
    pts = np.column_stack([2.0 * np.cos(angles), 2.0 * np.sin(angles)])     # a circle of radius 2
    ref = build_reference(pts, np.arange(len(pts)), angles, window=6)
    near_first = np.array([[2.0 * np.cos(-2.40), 2.0 * np.sin(-2.40)]])       # just past the first beam
    near_last = np.array([[2.0 * np.cos(2.40), 2.0 * np.sin(2.40)]])          # just past the last beam
    assert find_correspondences(ref, near_first, 0.2)[1][0] < 10
    assert find_correspondences(ref, near_last, 0.2)[1][0] > 1070
