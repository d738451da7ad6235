"""The planned loop meets the car's curvature limit and keeps the margin, on the course maps and on random
tracks whose narrow spots (a box beside a wall) made the plain elastic band kink above the limit."""
import os
from dataclasses import replace

import numpy as np
import pytest

from project4.control.mission import MainConfig
from project4.maps import load_map
from project4.maps.track_generator import TrackConfig, generate_track
from project4.planning.circuit import plan_circuit
from project4.planning.map_rotation import RotatedMap
from project4.planning.polyline import closed_curvature
from project4.planning.rrt import PlanningError

from data_paths import COURSE_DATA, COURSE_MAP, require
from project4.testing import seeded_rng

REPO = os.path.join(os.path.dirname(__file__), '..', '..')
CFG = MainConfig()
LIMIT = CFG.kappa_limit  # tan(0.2) / 0.325 = 0.624 1/m


def _track(seed, tmp_path, rng=None):
    track = generate_track(rng or seeded_rng(seed), TrackConfig())
    path = track.save(str(tmp_path / f'track{seed}'))
    return RotatedMap.from_occupancy(load_map(path)), tuple(track.start_pose)


def _plan(rot, start, rng_seed=0, **smoothing):
    return plan_circuit(rot, start, CFG.waypoint_config(), CFG.rrt_config(),
                        replace(CFG.smoothing_config(), **smoothing), rng=seeded_rng(rng_seed))


def _check(c, rot):
    kappa, _ = closed_curvature(c.path)
    assert np.abs(kappa).max() <= LIMIT
    assert np.abs(c.kappa).max() <= LIMIT
    assert c.clearance.min() >= CFG.margin * rot.res          # the margin, Euclidean
    assert not c.tree.blocked(c.path).any()                    # ... and the RRT's square-dilated check
    step = np.hypot(*np.diff(np.vstack([c.path, c.path[:1]]), axis=0).T)
    assert step.max() < 0.3                                    # closed and evenly sampled: no gap hides a kink


def test_limit_is_the_rrt_sharpest_arc():
    assert LIMIT == pytest.approx(np.tan(0.2) / 0.325)
    assert LIMIT < np.tan(CFG.max_steering) / CFG.wheelbase


@pytest.mark.parametrize('name', ['course track', 'course slam_map'])
def test_course_maps(name):
    path = COURSE_MAP if name == 'course track' else os.path.join(COURSE_DATA, 'mymap.yaml')
    require(path)
    rot = RotatedMap.from_occupancy(load_map(path))
    c = _plan(rot, (-3.5, 12.0, 0.0))
    assert c.smoothed
    _check(c, rot)


@pytest.mark.parametrize('seed, rng_seed', [(5, 0), (5, 2), (11, 0)])
def test_random_tracks_with_a_narrow_spot(seed, rng_seed, tmp_path):
    rot, start = _track(seed, tmp_path)
    c = _plan(rot, start, rng_seed)
    assert c.smoothed
    _check(c, rot)


def test_without_the_repair_the_check_refuses_the_kinked_loop(tmp_path):
    # track 5 is the scenario (its narrow spot beside a box), so its seed stays fixed: the plain band ends
    # above the limit there, and the RRT arcs kink where the loop closes, for about half of the RRT's draws
    # (11 of 20 seeds); over 12 draws at least one band is refused (none: p ~ 1e-4), and then the
    # minimum-curvature line (or nothing) is what the plan returns, within the limit
    rot, start = _track(5, tmp_path, rng=np.random.default_rng(5))   # fixed scenario
    refused = 0
    for rng_seed in range(12):
        try:
            c = _plan(rot, start, rng_seed, repair_rounds=0)
        except PlanningError as e:
            assert 'curvature limit' in str(e)
            refused += 1
            continue
        assert np.abs(closed_curvature(c.path)[0]).max() <= LIMIT
        refused += c.line != 'band'
    assert refused >= 1
