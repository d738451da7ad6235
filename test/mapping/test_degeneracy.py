"""Degenerate scan matches: the match information of a corridor, and keeping odometry where the scan says nothing."""
import numpy as np

from project4.laser_scan import LaserScan
from project4.mapping import scan_correlation as sc
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig
from project4.testing import seeded_rng


def corridor_scan(x, end_wall=None, half_width=0.92, max_range=8.0, beams=541):
    """Endpoints (B, 2) in the frame of a sensor at (x, 0, 0), hit (B,): walls y = +-half_width (x in -20..20),
    and a cross wall at x = end_wall if given; beams over +-135 deg."""
    a = np.linspace(-2.35, 2.35, beams)
    c, s = np.cos(a), np.sin(a)
    r = np.where(np.abs(s) > 1e-9, half_width / np.abs(s + 1e-12), np.inf)
    if end_wall is not None:
        r = np.minimum(r, np.where(c > 1e-9, (end_wall - x) / np.maximum(c, 1e-9), np.inf))
    hit = r < max_range
    r = np.minimum(r, max_range)
    return np.stack([r * c, r * s], axis=1), hit


def corridor_field(end_wall=None):
    g = LogOddsGrid(0.05, (-10, -3, 10, 3))
    for x in np.arange(-2.0, 2.01, 0.25):
        pts, hit = corridor_scan(x, end_wall)
        g.integrate((x, 0.0), pts + [x, 0.0], hit)
    return sc.DistanceField(g, cap=0.15)


def test_a_featureless_corridor_has_no_information_along_it():
    f = corridor_field()
    pts, hit = corridor_scan(0.0)
    info = sc.match_information(f, np.zeros((1, 3)), pts[hit], f.cap)[0]
    assert info[0, 0] < 1.0                       # along x: nothing
    assert info[1, 1] > 100                       # across: every side-wall point
    closed = corridor_field(end_wall=4.0)
    pts, hit = corridor_scan(0.0, end_wall=4.0)
    info = sc.match_information(closed, np.zeros((1, 3)), pts[hit], closed.cap)[0]
    assert info[0, 0] > 30                        # the end wall pins x


def test_keep_constrained_undoes_only_the_unconstrained_part_of_a_correction():
    predicted = np.array([[1.0, 2.0, 0.3]])
    matched = predicted + [[0.10, 0.02, 0.01]]
    c, s = np.cos(0.3), np.sin(0.3)
    # information of a corridor along the heading 0.3: 200 points across it, none along, yaw well fixed
    across = np.array([-s, c, 0.0])
    info = 200 * np.outer(across, across) + np.diag([0.0, 0.0, 500.0])
    out = sc.keep_constrained(matched, predicted, info[None], 10.0)[0]
    corr = out - predicted[0]
    assert abs(c * corr[0] + s * corr[1]) < 0.01                                  # along: odometry's
    lateral_in = -s * 0.10 + c * 0.02
    assert abs((-s * corr[0] + c * corr[1]) - lateral_in * 200 / 210) < 1e-9       # across: the match's
    assert abs(corr[2] - 0.01 * 500 / 510) < 1e-9
    full = sc.keep_constrained(matched, predicted, (1e9 * np.eye(3))[None], 10.0)
    np.testing.assert_allclose(full, matched, atol=1e-6)
    np.testing.assert_allclose(sc.keep_constrained(matched, predicted, np.zeros((1, 3, 3)), 10.0), predicted)


def test_slam_keeps_the_odometry_along_a_featureless_corridor():
    # drive 4 m along a corridor with 2 % too short odometry that also drifts 0.16 m sideways. The scan cannot
    # tell the along position, and the map ahead is always newer than the one behind: a plain match slides the
    # pose along the corridor by a random amount (0.00-0.36 m over 8 seeds). With the degeneracy handling the
    # along position stays within 0.07 m of the odometry's over those seeds, while the side walls still
    # correct the lateral drift.
    xs = np.arange(0.0, 4.0, 0.05)
    a = np.linspace(-2.35, 2.35, 541)
    cfg = SlamConfig(particles=10, degeneracy_min_eigenvalue=10.0, maxUrange=8.0, xmin=-10, xmax=10, ymin=-3, ymax=3)
    for seed in (5, 6, 7):
        rng = seeded_rng(seed)
        slam = ParticleSlam(cfg, (0.0, 0.0, 0.0), seeded_rng(seed + 10))
        for k, x in enumerate(xs):
            pts, hit = corridor_scan(x)
            r = np.where(hit, np.hypot(pts[:, 0], pts[:, 1]) + rng.normal(0, 0.005, len(a)), np.inf)
            odom = np.array([0.98 * x, 0.002 * k, 0.0])
            slam.process_scan(odom, LaserScan.from_angles(r, a, 0.05, 8.0, 0.1 * k))
        final = slam.particles[slam.best]
        assert abs(0.98 * xs[-1] - final[0]) < 0.12
        assert abs(final[1]) < 0.02 and abs(final[2]) < 0.01        # the odometry: 0.158 m sideways