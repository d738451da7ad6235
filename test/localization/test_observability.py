"""observability.py: the best rigid rival of a driven path and the log-likelihood ratio against it."""
import numpy as np
import pytest

from room_world import ScanSim
from project4.geometry import wrap_angle
from project4.localization import select_beams
from project4.localization import observability as obs
from project4.localization.likelihood_field import LikelihoodFieldModel
from project4.maps import OccupancyMap
from project4.testing import seeded_rng

RES = 0.05


def corridor(notches):
    """A closed 7 m x 1.6 m corridor (centre (0, 0)), free width 0.8 m, with 1.0 m x 0.3 m notches cut into the walls at
    notches [(x centre [m], +1 top wall / -1 bottom wall)]."""
    w, h = int(7.0 / RES), int(1.6 / RES)
    data = np.zeros((h, w), dtype=np.int8)
    data[:2, :] = data[-2:, :] = 100
    data[:, :2] = data[:, -2:] = 100
    # the notches are pockets in the walls: the walls are thickened and the pocket left free
    data[:8, :] = 100
    data[-8:, :] = 100
    for x, side in notches:
        i0, i1 = int(round((x - 0.5 + 3.5) / RES)), int(round((x + 0.5 + 3.5) / RES))
        if side > 0:
            data[-8:-2, i0:i1] = 0
        else:
            data[2:8, i0:i1] = 0
    return OccupancyMap(data, RES, (-3.5, -0.8, 0.0))


def drive(occ, start_x, travel, every=0.1, noise=0.0, seed=0):
    """Path along +x from (start_x, 0, 0) with scans (181 beams, +-135 deg, 10 m) every `every` m."""
    sim = ScanSim(occ, beams=181, noise=noise, laser_pose=(0.0, 0.0, 0.0))
    n = int(round(travel / every)) + 1
    path = np.column_stack([start_x + every * np.arange(n), np.zeros(n), np.zeros(n)])
    rng = seeded_rng(seed)
    beams = [select_beams(sim.laser_scan(sim.scan(p, rng)), 60)
             for p in path]
    return path, beams


def model(occ):
    return LikelihoodFieldModel(occ, 0.5, 0.5, 0.2, 1.0)


def search(occ, path, beams):
    return obs.best_rivals(model(occ), occ, path, beams, np.zeros(3), coarse_xy=0.1, coarse_a=np.radians(5.0),
                           coarse_every=5, per_horizon=3)


def test_point_symmetric_corridor_mirror_is_a_tie():
    # notches at (+1.5, top) and (-1.5, bottom): the corridor is symmetric under the 180 deg turn about (0, 0)
    occ = corridor([(1.5, +1), (-1.5, -1)])
    path, beams = drive(occ, -1.5, 3.0)
    rivals = search(occ, path, beams)
    llr, best = obs.ratio_curves(rivals)
    r = rivals.starts[best[-1]]
    # the best rival is the mirror start (1.5, 0, pi), and the scans cannot tell it from the truth
    assert np.hypot(r[0] - 1.5, r[1]) < 0.05 and abs(wrap_angle(r[2] - np.pi)) < 0.02
    assert np.all(np.abs(llr) < 1.0)
    assert obs.first_for_good(llr, 3.0) is None


def test_asymmetric_corridor_ratio_grows():
    # only the top notch at +1.5: driving +x from -1.5 the truth sees it on its left, the mirror would need
    # one on the bottom wall at -1.5
    occ = corridor([(1.5, +1)])
    path, beams = drive(occ, -1.5, 3.0)
    rivals = search(occ, path, beams)
    llr, _ = obs.ratio_curves(rivals)
    assert np.all(np.isfinite(llr))
    assert llr[-1] > 30.0
    assert llr[-1] > llr[0] + 20.0
    assert obs.first_for_good(llr, 3.0) is not None
    # no rival start lies in the truth's neighbourhood
    assert np.all(obs.outside_truth(rivals.starts, path[0], 0.5, 0.2))


def test_noisy_scans_rerefined_rival_still_a_tie():
    occ = corridor([(1.5, +1), (-1.5, -1)])
    path, beams = drive(occ, -1.5, 3.0)
    rivals = search(occ, path, beams)
    # noise makes the ratio a random walk: over 30 seeds its largest |llr| on this drive was 2.4-4.7 nats,
    # an asymmetric corridor's grows past 30
    for seed in (3, 4, 5):
        _, noisy = drive(occ, -1.5, 3.0, noise=0.01, seed=seed)
        rs = obs.rerefine(model(occ), occ, obs.subset(rivals, obs.leading(rivals)), path, noisy, np.zeros(3))
        llr, _ = obs.ratio_curves(rs)
        assert np.all(np.abs(llr) < 8.0)


def test_first_for_good_and_exclusion():
    assert obs.first_for_good(np.array([0.0, 5.0, 1.0, 4.0, 6.0]), 3.0) == 3
    assert obs.first_for_good(np.array([4.0, 5.0]), 3.0) == 0
    assert obs.first_for_good(np.array([4.0, 1.0]), 3.0) is None
    starts = np.array([[0.3, 0.0, 0.1], [0.3, 0.0, 0.3], [0.6, 0.0, 0.0], [0.0, 0.0, np.pi]])
    assert obs.outside_truth(starts, np.zeros(3), 0.5, 0.2).tolist() == [False, True, True, True]


def test_off_free_space_is_impossible():
    occ = corridor([])
    path, beams = drive(occ, -1.0, 0.2)
    wall = np.array([[0.0, 0.75, 0.0]])   # inside the top wall
    f = obs.path_fits(model(occ), occ, wall, path, beams, np.zeros(3))
    assert np.all(f == -np.inf)
    with pytest.raises(ValueError, match='one scan per pose'):
        obs.path_fits(model(occ), occ, wall, path, beams[:1], np.zeros(3))
