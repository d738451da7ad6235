"""The minimum-curvature line: the bounded least squares it solves, and the wide line through a hairpin."""
import numpy as np
from scipy import sparse
from scipy.optimize import lsq_linear

from project4.planning.polyline import closed_curvature
from project4.planning.racing_line import RacingLineConfig, box_least_squares, min_curvature_line
from project4.planning.smoothing import ClearanceField, SmoothingConfig, path_report, smooth_closed_path
from project4.planning.waypoints import clearance_map, find_loop
from project4.testing import seeded_rng

from planning_helpers import stadium_track


def test_box_least_squares_matches_a_dense_bounded_solver():
    rng = seeded_rng(0)
    a = sparse.vstack([sparse.random(60, 40, density=0.2, random_state=rng), 0.1 * sparse.identity(40)]).tocsr()
    b = rng.normal(0, 1, a.shape[0])
    lo, hi = -rng.uniform(0, 0.3, 40), rng.uniform(0, 0.3, 40)
    x = box_least_squares(a, b, lo, hi)
    ref = lsq_linear(a.toarray(), b, bounds=(lo, hi), method='bvls').x
    assert np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12)
    cost = lambda v: float(np.sum((a @ v - b) ** 2))   # noqa: E731
    assert cost(x) <= cost(ref) * (1 + 1e-6) + 1e-9


def test_the_line_takes_the_wide_way_through_a_hairpin():
    # centre-line radius 1.1 m, corridor 1.2 m: the widest turn keeping 0.4 m has radius 1.3 m (0.77 1/m);
    # the elastic band's taut line hugs the inside (radius ~0.85 m, above 1.1 1/m)
    rot, _, start = stadium_track(radius=1.1, width=1.2)
    _, dist = clearance_map(rot, 0.0)
    field = ClearanceField(dist, rot.res, rot.map_origin_x, rot.map_origin_y)
    loop, _ = find_loop(rot, start)
    band = smooth_closed_path(loop, field, SmoothingConfig(kappa_limit=1.0))
    line = min_curvature_line(band, field, RacingLineConfig(clearance=0.4))
    k_band, _, _ = path_report(band, field)
    k_line, c_line, _ = path_report(line, field)
    assert k_band > 1.1
    assert 0.77 - 0.02 <= k_line <= 0.9
    assert c_line >= 0.4 - 0.02
    turning = np.sum(closed_curvature(line)[0] * np.hypot(*np.diff(np.vstack([line, line[:1]]), axis=0).T))
    assert abs(abs(turning) - 2 * np.pi) < 0.1                                  # still one loop
