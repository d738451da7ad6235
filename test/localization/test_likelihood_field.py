"""Likelihood-field values against a brute-force distance, with the half-cell convention."""
import numpy as np
import pytest

from project4.laser_scan import LaserScan
from project4.localization.beams import Beams, select_beams
from project4.localization.likelihood_field import LikelihoodFieldModel, LikelihoodFieldProbModel
from project4.maps import OccupancyMap
from project4.testing import seeded_rng

RES = 0.1
ORIGIN = (-1.0, 0.5, 0.0)


def _map():
    data = np.zeros((30, 40), dtype=np.int8)
    data[5, 7] = data[20, 30] = data[12, 12:18] = 100
    return OccupancyMap(data, RES, ORIGIN)


def _brute_distance(occ, x, y, cap):
    """Distance from the centre of the cell holding (x, y) to the nearest occupied cell centre."""
    i = int(np.floor((x - occ.origin[0]) / occ.resolution))
    j = int(np.floor((y - occ.origin[1]) / occ.resolution))
    if not (0 <= i < occ.width and 0 <= j < occ.height):
        return cap
    jj, ii = np.nonzero(occ.occupied)
    d = np.hypot(ii - i, jj - j).min() * occ.resolution
    return min(d, cap)


def test_single_beam_values_match_brute_force():
    occ = _map()
    z_hit, z_rand, sigma, cap, rmax = 0.6, 0.3, 0.15, 0.8, 5.0
    lf = LikelihoodFieldModel(occ, z_hit, z_rand, sigma, cap)
    prob = LikelihoodFieldProbModel(occ, z_hit, z_rand, sigma, cap)
    rng = seeded_rng(3)
    particles = np.column_stack([rng.uniform(-1.5, 3.5, 300), rng.uniform(0.0, 4.0, 300),
                                 rng.uniform(-np.pi, np.pi, 300)])
    laser = np.array([0.1, -0.05, 0.3])
    beams = Beams(np.array([1.3]), np.array([0.4]), rmax)
    got_lf = lf.log_likelihood(particles, beams, laser)
    got_prob = prob.log_likelihood(particles, beams, laser)
    for k, (x, y, t) in enumerate(particles):
        lx = x + np.cos(t) * laser[0] - np.sin(t) * laser[1]
        ly = y + np.sin(t) * laser[0] + np.cos(t) * laser[1]
        ex, ey = lx + 1.3 * np.cos(t + laser[2] + 0.4), ly + 1.3 * np.sin(t + laser[2] + 0.4)
        d = _brute_distance(occ, ex, ey, cap)
        pz = z_hit * np.exp(-d * d / (2 * sigma ** 2)) + z_rand / rmax
        assert got_lf[k] == pytest.approx(np.log(1 + pz ** 3), rel=1e-5, abs=1e-6)
        assert got_prob[k] == pytest.approx(np.log(pz), rel=1e-5, abs=1e-6)


def test_cell_centre_convention_not_rounded():
    """A point 0.3 cell right of an occupied cell's left edge is inside that cell (distance 0)."""
    occ = _map()
    lf = LikelihoodFieldModel(occ, 1.0, 0.0, 0.2, 1.0)
    # occupied cell (7, 5): spans x in [-0.3, -0.2), y in [1.0, 1.1)
    beams = Beams(np.array([1.0]), np.array([0.0]), 10.0)
    inside = np.array([[-0.27 - 1.0, 1.02, 0.0]])     # endpoint x = -0.27: in the cell
    left = np.array([[-0.31 - 1.0, 1.02, 0.0]])       # endpoint x = -0.31: the cell to its left
    assert np.exp(lf.log_likelihood(inside, beams, np.zeros(3)))[0] == pytest.approx(2.0)
    d = RES
    assert np.exp(lf.log_likelihood(left, beams, np.zeros(3)))[0] == pytest.approx(1 + np.exp(-d * d / 0.08) ** 3, rel=1e-5)


def test_max_range_and_nan_beams_are_skipped_and_outside_map_gets_cap():
    occ = _map()
    lf = LikelihoodFieldModel(occ, 0.5, 0.5, 0.2, 1.0)
    p = np.array([[0.0, 1.0, 0.0]])
    none = Beams(np.array([5.0, np.nan]), np.array([0.0, 0.1]), 5.0)
    assert lf.log_likelihood(p, none, np.zeros(3))[0] == 0.0
    far = Beams(np.array([4.9]), np.array([np.pi]), 5.0)      # endpoint x = -4.9: outside the map
    pz = 0.5 * np.exp(-1.0 / 0.08) + 0.5 / 5.0
    assert lf.log_likelihood(p, far, np.zeros(3))[0] == pytest.approx(np.log1p(pz ** 3), rel=1e-5)


def test_beam_selection_follows_amcl_step_and_range_rules():
    ranges = np.linspace(0.05, 20, 1081)
    ranges[18] = np.nan
    b = select_beams(LaserScan(ranges, -2.0, 0.004, 0.1, 30.0), 60, laser_min_range=-1, laser_max_range=12.0)
    assert b.ranges.size == 61                       # step (1081 - 1) // 59 = 18
    assert b.range_max == 12.0
    assert b.bearings[1] == pytest.approx(-2.0 + 18 * 0.004)
    assert b.ranges[0] == 12.0                       # below range_min: a max-range reading
    assert np.isnan(b.ranges[1])
    assert np.all(b.ranges[np.isfinite(b.ranges)] <= 12.0)
    with pytest.raises(ValueError, match='empty'):
        select_beams(LaserScan([], 0.0, 0.01, 0.1, 10.0), 30)


def _wall_and_skipping_model(max_dist):
    """A 2 m x 2 m map with a wall at x in [3.0, 3.1), a beam-skipping model on it, and 50 particles in a row."""
    data = np.zeros((40, 40), dtype=np.int8)
    data[:, 30] = 100
    occ = OccupancyMap(data, RES, (0.0, 0.0, 0.0))
    m = LikelihoodFieldProbModel(occ, 0.5, 0.5, 0.2, max_dist, do_beamskip=True, beam_skip_distance=0.3,
                                 beam_skip_threshold=0.3, beam_skip_error_threshold=0.9)
    return occ, m, np.column_stack([np.full(50, 1.0), np.linspace(1.5, 2.5, 50), np.zeros(50)])


def test_beam_skipping_drops_beams_most_particles_disagree_with():
    occ, m, p = _wall_and_skipping_model(1.0)
    # beam 0 hits the wall (agrees); beam 1 ends in open space 2 m from it (a person in the way)
    beams = Beams(np.array([2.05, 0.5]), np.array([0.0, 0.0]), 10.0)
    full = m.log_likelihood(p, beams, np.zeros(3), converged=False)
    skipped = m.log_likelihood(p, beams, np.zeros(3), converged=True)
    assert list(m.last_used_beams) == [True, False]
    only_first = LikelihoodFieldProbModel(occ, 0.5, 0.5, 0.2, 1.0).log_likelihood(
        p, Beams(beams.ranges[:1], beams.bearings[:1], 10.0), np.zeros(3))
    assert np.allclose(skipped, only_first)
    assert np.all(full < skipped)
    # when (almost) every beam disagrees, all are used again
    lost = Beams(np.array([0.5, 0.6]), np.array([0.0, 0.1]), 10.0)
    m.log_likelihood(p, lost, np.zeros(3), converged=True)
    assert m.last_used_beams.all()


def test_beam_skipping_never_counts_an_endpoint_off_the_map_as_agreeing():
    """amcl counts a beam's agreement only for endpoints on the map: off it the distance is
    laser_likelihood_max_dist, which may be below beam_skip_distance."""
    _, m, p = _wall_and_skipping_model(0.2)
    # beam 0 hits the wall; beam 1 points backwards and ends 1 m beyond the map's left edge
    beams = Beams(np.array([2.05, 2.0]), np.array([0.0, np.pi]), 10.0)
    m.log_likelihood(p, beams, np.zeros(3), converged=True)
    assert list(m.last_used_beams) == [True, False]

def test_rotated_map_origin():
    occ = _map()
    yaw = 0.7
    rot = OccupancyMap(occ.data, RES, (2.0, -1.0, yaw))
    a = LikelihoodFieldModel(occ, 0.5, 0.5, 0.2, 1.0)
    b = LikelihoodFieldModel(rot, 0.5, 0.5, 0.2, 1.0)
    rng = seeded_rng(0)
    local = np.column_stack([rng.uniform(-1, 3, 100), rng.uniform(0.5, 3.5, 100), rng.uniform(-3, 3, 100)])
    # the same poses relative to each map's origin give the same likelihoods
    from project4.geometry import compose, relative
    world = compose(np.array(rot.origin), relative(np.array(occ.origin), local))
    beams = Beams(np.array([0.7, 1.5, 2.0]), np.array([-1.0, 0.0, 1.0]), 8.0)
    assert np.allclose(a.log_likelihood(local, beams, np.zeros(3)), b.log_likelihood(world, beams, np.zeros(3)), atol=1e-5)


@pytest.mark.parametrize('cls', [LikelihoodFieldModel, LikelihoodFieldProbModel])
def test_fit_alone_and_shared_cell_lookup_match_the_table_lookups(cls):
    """mean_log_likelihood == the fit of log_likelihood_and_fit; the nearest-cell path indexes both tables
    with one cell computation and must give the per-table lookup's values."""
    occ = _map()
    lf = cls(occ, 0.5, 0.5, 0.2, 1.0)
    rng = seeded_rng(0)
    p = np.column_stack([rng.uniform(-0.8, 2.8, 200), rng.uniform(0.7, 3.3, 200), rng.uniform(-np.pi, np.pi, 200)])
    beams = Beams(np.array([0.3, 1.2, 2.5, np.nan, 5.0]), np.array([-1.0, -0.2, 0.4, 0.8, 1.5]), 5.0)
    lp = np.array([0.1, 0.0, 0.05])
    log_p, fit = lf.log_likelihood_and_fit(p, beams, lp)
    np.testing.assert_allclose(lf.mean_log_likelihood(p, beams, lp), fit, rtol=1e-12)
    used = np.array([True, True, True, False, False])
    u, v = lf.endpoint_coords(p, beams.ranges[used], beams.bearings[used], lp)
    np.testing.assert_allclose(fit, lf.lookup(np.log(lf.pz_table(5.0)).astype(np.float32).ravel(), u, v).mean(axis=1), rtol=1e-6)
    if cls is LikelihoodFieldModel:
        np.testing.assert_allclose(log_p, np.log1p(lf.lookup((lf.pz_table(5.0) ** 3).astype(np.float32).ravel(), u, v).sum(axis=1)), rtol=1e-6)
