"""The planning pipeline: a smoothed closed loop within the clearance and curvature limits."""
import numpy as np

from project4.planning.circuit import plan_circuit
from project4.planning.polyline import closed_curvature
from project4.planning.smoothing import ClearanceField, SmoothingConfig, path_report, smooth_closed_path
from project4.planning.waypoints import clearance_map

from planning_helpers import ring_track, winds_around
from project4.testing import seeded_rng


def test_course_circuit(course_rot):
    c = plan_circuit(course_rot, (-3.5, 12.0, 0.0), rng=seeded_rng(0))
    assert c.smoothed
    assert not c.tree.blocked(c.path).any()
    assert c.clearance.min() >= 0.3
    assert np.abs(c.kappa).max() <= 0.62  # tan(0.2) / 0.325
    assert winds_around(c.path, (0.0, 0.0))
    assert np.hypot(*(c.path[0] - (-3.5, 12.0))) < 1.0
    length = np.hypot(*np.diff(np.vstack([c.path, c.path[:1]]), axis=0).T).sum()
    assert 50.0 < length < 65.0


def test_smoothing_reduces_curvature_and_keeps_clearance():
    rot, grid = ring_track()
    _, dist = clearance_map(rot)
    field = ClearanceField(dist, rot.res, rot.map_origin_x, rot.map_origin_y)
    # a jagged rectangle along the corridor's centre line
    x0, y0 = grid.origin[0] + 0.5 + 1.25, grid.origin[1] + 0.5 + 1.25
    corners = np.array([[x0, y0], [x0 + 9.5, y0], [x0 + 9.5, y0 + 5.5], [x0, y0 + 5.5]])
    t = np.linspace(0, 1, 60, endpoint=False)[:, None]
    loop = np.vstack([a + t * (b - a) for a, b in zip(corners, np.roll(corners, -1, 0))])
    loop += seeded_rng(0).normal(0, 0.05, loop.shape)
    cfg = SmoothingConfig(clearance=0.4, kappa_max=0.6)
    out = smooth_closed_path(loop, field, cfg)
    kmax, cmin, _ = path_report(out, field)
    assert kmax <= 0.65
    assert cmin >= 0.38
    assert np.abs(closed_curvature(loop)[0]).max() > 3.0  # the input was far rougher
