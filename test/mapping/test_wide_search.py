"""The exhaustive coarse-to-fine search that corrects odometry steps beyond hill climbing's reach."""
import numpy as np

from project4.geometry import compose, relative
from project4.mapping import scan_correlation as sc
from project4.mapping.log_odds_grid import LogOddsGrid


def room_scan(pose, beams=360):
    """Endpoints (B, 2) in the frame of pose (3,) of an L-shaped room's walls (x in -3..3, y in -2..2, a 1 x 1 m
    block in the corner x > 2, y > 1), one beam per degree (an exact ray cast)."""
    a = pose[2] + np.linspace(-np.pi, np.pi, beams, endpoint=False)
    c, s = np.cos(a), np.sin(a)
    segs = [((-3, -2), (3, -2)), ((3, -2), (3, 1)), ((3, 1), (2, 1)), ((2, 1), (2, 2)), ((2, 2), (-3, 2)),
            ((-3, 2), (-3, -2))]
    r = np.full(beams, np.inf)
    for (x0, y0), (x1, y1) in segs:
        ex, ey = x1 - x0, y1 - y0
        den = c * ey - s * ex
        with np.errstate(divide='ignore', invalid='ignore'):
            t = ((x0 - pose[0]) * ey - (y0 - pose[1]) * ex) / den
            u = ((x0 - pose[0]) * s - (y0 - pose[1]) * c) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
        r = np.where(ok & (t < r), t, r)
    world = np.stack([pose[0] + r * c, pose[1] + r * s], axis=1)
    return relative(np.tile(pose, (beams, 1)), np.column_stack([world, np.zeros(beams)]))[:, :2]


def test_correlative_search_finds_a_pose_far_outside_hill_climbing_reach():
    g = LogOddsGrid(0.05, (-4, -3, 4, 3))
    for p in ([-1.0, 0.0, 0.0], [0.0, -0.5, 0.3], [1.0, 0.3, -0.2]):
        pts = room_scan(np.array(p))
        g.integrate(p[:2], compose(np.array(p), np.column_stack([pts, np.zeros(len(pts))]))[:, :2],
                    np.ones(len(pts), bool))
    f = sc.DistanceField(g, cap=0.15)
    true = np.array([0.2, 0.1, 0.5])
    scan = room_scan(true)
    guess = compose(true, np.array([0.2, -0.15, np.radians(14)]))   # odometry 14 deg and 0.25 m off
    found = sc.correlative_search(f, guess, scan, 0.05, 0.4, 0.3)
    assert np.hypot(*(found[:2] - true[:2])) < 0.03 and abs(found[2] - true[2]) < np.radians(1.0)
    far = compose(true, np.array([-0.25, 0.2, -np.radians(20)]))
    found = sc.correlative_search(f, far, scan, 0.05, 0.4, 0.3)
    assert np.hypot(*(found[:2] - true[:2])) < 0.03 and abs(found[2] - true[2]) < np.radians(1.0)
    stay = sc.correlative_search(f, true, scan, 0.05, 0.4, 0.3)       # from the right pose: no spurious move
    assert np.hypot(*(stay[:2] - true[:2])) < 0.02 and abs(stay[2] - true[2]) < np.radians(0.5)


def test_correlative_search_keeps_the_pose_where_the_map_says_nothing():
    g = LogOddsGrid(0.05, (-4, -3, 4, 3))
    g.integrate((0.0, 0.0), np.array([[2.5, 0.0]]), np.ones(1, bool))        # one wall cell, far from the points
    f = sc.DistanceField(g, cap=0.15)
    pose = np.array([-2.0, -1.0, 0.3])
    lonely = np.array([[0.5, 0.0], [0.4, 0.3]])                             # endpoints nowhere near it
    np.testing.assert_allclose(sc.correlative_search(f, pose, lonely, 0.05, 0.4, 0.3), pose, atol=1e-12)

