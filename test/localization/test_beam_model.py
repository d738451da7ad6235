import numpy as np
import pytest

from project4.localization.beam_model import BeamModel
from project4.localization.beams import Beams
from project4.localization.raycast import GridRayCaster
from project4.maps import OccupancyMap


def _corridor():
    data = np.zeros((40, 100), dtype=np.int8)      # 5 m x 2 m at 0.05 m
    data[:, 80:82] = 100                            # a wall with its face at x = 4.0
    data[30, 10:20] = -1                            # an unknown strip (blocks rays, as amcl)
    return OccupancyMap(data, 0.05, (0.0, 0.0, 0.0))


def test_raycast_distances_to_cell_faces():
    c = GridRayCaster(_corridor())
    r = c.cast(0.8, 0.6, np.array([0.0, np.pi / 2, np.pi]), 10.0)
    assert r[0] == pytest.approx(3.2, abs=0.005)        # wall face at x = 4.0
    assert r[1] == pytest.approx(0.9, abs=0.005)        # unknown strip at y in [1.5, 1.55)
    assert r[2] == pytest.approx(0.8, abs=0.005)        # leaving the grid at x = 0 counts as a hit
    diag = c.cast(2.0, 0.5, np.array([np.arctan2(1.0, 2.0)]), 10.0)
    assert diag[0] == pytest.approx(np.hypot(2.0, 1.0), abs=0.01)
    assert c.cast(1.0, 0.6, np.array([0.0]), 2.0)[0] == 2.0   # nothing within max range


def test_beam_pz_terms_and_preference_for_true_pose():
    occ = _corridor()
    m = BeamModel(occ, z_hit=0.8, z_short=0.1, z_max=0.05, z_rand=0.05, sigma_hit=0.1, lambda_short=0.5)
    rmax = 8.0
    pz = m.beam_pz(np.array([3.0, 2.5, rmax, np.nan]), np.array([3.0, 3.0, 3.0, 3.0]), rmax)
    assert pz[0] == pytest.approx(0.8 + 0.05 / rmax)
    short = 0.8 * np.exp(-0.25 / 0.02) + 0.1 * 0.5 * np.exp(-0.5 * 2.5) + 0.05 / rmax
    assert pz[1] == pytest.approx(short)
    assert pz[2] == pytest.approx(0.8 * np.exp(-25 / 0.02) + 0.05)    # max reading: z_max, no z_rand
    assert pz[3] == pytest.approx(pz[2])                               # NaN counts as max range
    true = np.array([1.0, 0.6, 0.0])
    angles = np.linspace(-1.2, 1.2, 15)
    ranges = GridRayCaster(occ).cast(true[0], true[1], angles, rmax)
    beams = Beams(ranges, angles, rmax)
    cand = np.array([true, true + [0.2, 0, 0], true + [0, 0.1, 0], true + [0, 0, 0.1]])
    ll = m.log_likelihood(cand, beams, np.zeros(3))
    assert np.argmax(ll) == 0 and np.all(ll[1:] < ll[0] - 0.1)


def test_fit_is_the_mean_log_pz_that_the_recovery_and_lost_regime_use():
    """The filter's recovery signal and lost regime take the fit as a per-beam log-likelihood: for the beam
    model it must be mean_k log pz_k (amcl's 1 + sum pz^3 divided by the beam count told poses apart by
    hundredths of a nat and was positive)."""
    occ = _corridor()
    m = BeamModel(occ, z_hit=0.8, z_short=0.1, z_max=0.05, z_rand=0.05, sigma_hit=0.1, lambda_short=0.5)
    rmax = 8.0
    true = np.array([1.0, 0.6, 0.0])
    angles = np.linspace(-1.2, 1.2, 15)
    beams = Beams(GridRayCaster(occ).cast(true[0], true[1], angles, rmax), angles, rmax)
    cand = np.array([true, true + [1.0, 0.0, 0.0]])
    log_p, fit = m.log_likelihood_and_fit(cand, beams, np.zeros(3))
    np.testing.assert_allclose(log_p, m.log_likelihood(cand, beams, np.zeros(3)))
    expected = GridRayCaster(occ, unknown_blocks=True).cast(cand[:, :1], cand[:, 1:2], angles[None, :], rmax)
    np.testing.assert_allclose(fit, np.log(m.beam_pz(beams.ranges[None, :], expected, rmax)).mean(axis=1))
    np.testing.assert_allclose(m.mean_log_likelihood(cand, beams, np.zeros(3)), fit)
    assert np.all(fit < 0.0) and fit[0] > fit[1] + 1.0
