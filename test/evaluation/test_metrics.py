"""Localization metrics: beam endpoints, the near-wall share, cloud spread, estimate jumps, convergence."""
import numpy as np
import pytest

from project4.datasets.laser_log import LaserLog
from project4.evaluation.metrics import (beam_endpoints, cloud_position_std, cluster_position_std,
                                         concentrated_spread, convergence, estimate_jumps,
                                         log_near_wall_share, near_wall_share)
from project4.maps import OccupancyMap
from project4.testing import seeded_rng


def _room(size=100, res=0.1):
    """A 10 m x 10 m square room with one-cell walls, origin (-5, -5)."""
    data = np.zeros((size, size), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    return OccupancyMap(data, res, (-5.0, -5.0, 0.0))


def _scan_from_centre(n=36):
    """Ranges of a laser at the centre of the room facing +x, beams all round, to the wall cell centres."""
    angles = -np.pi + 2 * np.pi * np.arange(n) / n
    half = 4.95  # wall cell centres at +-4.95 m
    r = half / np.maximum(np.abs(np.cos(angles)), np.abs(np.sin(angles)))
    return r, angles


def test_beam_endpoints_with_laser_offset_and_invalid_beams():
    ends = beam_endpoints([[1.0, 2.0, np.pi / 2]], [[1.0, 2.0]], np.array([0.0, np.pi / 2]),
                          [0.5, 0.0, 0.0], np.array([[True, False]]))
    # laser 0.5 m ahead of the base (i.e. +y), beam 0 along +y for 1 m
    np.testing.assert_allclose(ends[0, 0], [1.0, 3.5], atol=1e-12)
    assert np.all(np.isnan(ends[0, 1]))


def test_near_wall_share_true_pose_vs_wrong_pose():
    room = _room()
    r, angles = _scan_from_centre()
    log = LaserLog(np.array([0.0, 1.0]), np.zeros((2, 3)), np.vstack([r, r]), angles[0],
                   angles[1] - angles[0], 0.0, 30.0, np.zeros(3))
    right = log_near_wall_share(room, log, np.zeros((2, 3)))
    assert right.share == 1.0 and right.beams == 72
    wrong = log_near_wall_share(room, log, np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.3]]))
    assert wrong.share < 0.5
    # an endpoint outside the grid is not near a wall; NaN endpoints are not counted
    s = near_wall_share(room, np.array([[[100.0, 0.0], [np.nan, np.nan], [4.95, 0.0]]]))
    assert s.beams == 2 and s.share == 0.5


def test_cloud_position_std():
    rng = seeded_rng(0)
    p = np.column_stack([rng.normal(0, 2.0, 20000), rng.normal(0, 0.5, 20000), np.zeros(20000)])
    assert cloud_position_std(p) == pytest.approx(2.0, rel=0.03)
    w = np.zeros(20000)
    w[:3] = 1.0
    assert cloud_position_std(p, w) < 6.0 and cloud_position_std(p[:1].repeat(5, 0)) == pytest.approx(0.0, abs=1e-12)


def test_estimate_jumps_follow_odometry():
    odom = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])
    est = np.array([[5.0, 5.0, np.pi / 2], [5.0, 6.0, np.pi / 2], [5.0, 8.0, np.pi / 2]])
    j = estimate_jumps(est, odom)
    assert np.isinf(j[0, 0])
    np.testing.assert_allclose(j[1:], [[0.0, 0.0], [1.0, 0.0]], atol=1e-12)


def test_convergence_needs_tight_and_stable_for_hold_seconds():
    t = np.arange(40) * 0.5  # 20 s
    odom = np.column_stack([t * 0.2, np.zeros_like(t), np.zeros_like(t)])  # 0.1 m per update
    est = odom + [3.0, 1.0, 0.0]
    std = np.where(t < 4.0, 2.0, 0.1)
    est[t < 4.0] += [[10.0, 0.0, 0.0]]     # wrong place while spread out
    std[t == 8.0] = 0.5                    # one loose update at 8 s breaks the windows from 4 s on
    c = convergence(t, std, est, odom, hold=5.0)
    assert c.index == int(np.flatnonzero(t == 8.5)[0])
    assert c.time == pytest.approx(8.5) and c.distance == pytest.approx(1.7)
    # a jump of the estimate after collapsing also delays convergence
    est2 = est.copy()
    est2[t >= 12.0] += [[2.0, 0.0, 0.0]]
    c2 = convergence(t, std, est2, odom, hold=5.0)
    assert c2.time == pytest.approx(12.5)
    # never converged
    c3 = convergence(t, np.full_like(t, 1.0), est, odom)
    assert c3.index == -1 and np.isnan(c3.time)


def test_cluster_spread_and_concentration():
    cov = np.zeros((2, 3, 3))
    cov[0, :2, :2] = [[0.04, 0.0], [0.0, 0.01]]
    cov[1, :2, :2] = [[0.5, 0.5], [0.5, 0.5]]  # a 1 m^2 spread along the diagonal
    np.testing.assert_allclose(cluster_position_std(cov), [0.2, 1.0])
    spread = concentrated_spread([0.2, 0.1], [0.95, 0.6])
    assert spread[0] == 0.2 and np.isinf(spread[1])
