"""PL-ICP recovers known rigid motions between synthetic scans."""
import dataclasses

import numpy as np
import pytest

from project4.geometry import relative
from project4.scan_matching.config import LaserScanMatcherConfig
from project4.scan_matching.correspondences import build_reference, scan_points
from project4.scan_matching.plicp import match

from lsm_worlds import make_scan
from project4.testing import seeded_rng

CFG = LaserScanMatcherConfig()


def _reference(scan):
    pts, beams = scan_points(scan)
    return build_reference(pts, beams, scan.angles, CFG.normal_fit_length, CFG.clustering_threshold, CFG.sigma,
                           CFG.corr_search_window)


@pytest.mark.parametrize('motion', [(0.05, -0.03, 0.04), (-0.12, 0.08, -0.10), (0.2, 0.0, 0.0)])
@pytest.mark.parametrize('tricks', [1, 0])
def test_recovers_known_motion_noise_free(room, motion, tricks):
    a = np.array([3.0, 2.5, 0.3])
    b = a.copy()
    b[:2] += np.array(motion[:2])
    b[2] += motion[2]
    truth = relative(a, b)
    cfg = dataclasses.replace(CFG, use_corr_tricks=tricks, max_iterations=30)
    res = match(_reference(make_scan(room, a)), scan_points(make_scan(room, b))[0], np.zeros(3), cfg)
    assert res.ok, res.reason
    assert np.hypot(*(res.pose[:2] - truth[:2])) < 1e-3
    assert abs(res.pose[2] - truth[2]) < np.radians(0.05)
    assert res.degenerate == 0


def test_recovers_motion_with_noise_and_reports_covariance(room):
    rng = seeded_rng(7)
    a, b = np.array([2.0, 3.0, -0.5]), np.array([2.06, 2.97, -0.46])
    truth = relative(a, b)
    errors = []
    for _ in range(5):
        res = match(_reference(make_scan(room, a, rng, 0.01)), scan_points(make_scan(room, b, rng, 0.01))[0],
                    np.zeros(3), CFG)
        assert res.ok and res.converged
        errors.append(res.pose - truth)
        assert np.all(np.linalg.eigvalsh(res.covariance) > 0)
        assert 0.005 < res.residual < 0.02           # the 0.01 m range noise, seen through the weights
    errors = np.array(errors)
    assert np.max(np.hypot(errors[:, 0], errors[:, 1])) < 3e-3
    assert np.max(np.abs(errors[:, 2])) < np.radians(0.1)


def test_point_to_point_mode_converges_less_precisely(room):
    a, b = np.array([3.0, 2.5, 0.0]), np.array([3.04, 2.52, 0.02])
    truth = relative(a, b)
    cfg = dataclasses.replace(CFG, use_point_to_line_distance=0, max_iterations=50)
    res = match(_reference(make_scan(room, a)), scan_points(make_scan(room, b))[0], np.zeros(3), cfg)
    assert res.ok
    assert np.hypot(*(res.pose[:2] - truth[:2])) < 0.02


def test_corridor_is_degenerate_along_its_axis_and_keeps_the_guess(corridor):
    a = np.array([20.0, 1.1, 0.0])
    b = np.array([20.06, 1.13, 0.01])
    truth = relative(a, b)
    guess = truth + np.array([0.02, 0.0, 0.0])      # wrong along the corridor only
    res = match(_reference(make_scan(corridor, a)), scan_points(make_scan(corridor, b))[0], guess, CFG)
    assert res.ok
    assert res.degenerate == 1
    assert abs(res.pose[0] - guess[0]) < 1e-3       # along the corridor: the guess is kept ...
    assert abs(res.pose[1] - truth[1]) < 1e-3       # ... across it and in yaw: the match
    assert abs(res.pose[2] - truth[2]) < np.radians(0.05)
    assert res.covariance[0, 0] > 100 * res.covariance[1, 1]


def test_too_few_points_fails_cleanly(room):
    scan = make_scan(room, np.array([3.0, 2.5, 0.0]))
    pts = scan_points(scan)[0][:10]
    res = match(_reference(scan), pts, np.zeros(3), CFG)
    assert not res.ok and 'too few' in res.reason
