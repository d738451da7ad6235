"""Global localization on a slice of CMU Wean Hall robotdata1 through the AMCL library (the node's code)."""
import os

import numpy as np
import pytest

from project4.datasets.cmu_wean import read_wean_log, read_wean_map
from project4.evaluation.replay import WEAN_PARAMS, make_config, replay_log, summarize
from project4.geometry import wrap_angle
from project4.maps import distance_to_obstacles
from project4.testing import seeded_rng
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs',
                    'cmu_wean')
pytestmark = pytest.mark.skipif(not os.path.isdir(DATA), reason=missing_reason(DATA))

# Where robotdata1's robot is 80 s into the log (map frame): the pose on which every global-localization
# run agreed (seeds 0-5, with 20000 and with 40000 particles, to 0.15 m); a regression reference, not
# ground truth. The corridor repeats itself every few metres, so the near-wall share alone cannot tell
# a slip of 6 m along it (one such run kept a share of 0.83).
POSE_AT_80S = np.array([40.35, 39.5, 3.1])


@pytest.fixture(scope='module')
def run():
    """The first 80 s of robotdata1 (about 24 m of driving), from a uniform start over the whole map."""
    occ = read_wean_map(os.path.join(DATA, 'wean.dat.gz'))
    log = read_wean_log(os.path.join(DATA, 'robotdata1.log.gz')).between(0.0, 80.0)
    config = make_config(WEAN_PARAMS)
    result = replay_log(log, occ, config, seeded_rng(0), initial='global')
    return occ, log, config, result, distance_to_obstacles(occ)


def test_global_localization_on_a_slice_converges_onto_the_walls(run):
    occ, log, config, result, dist = run
    s = summarize(result, log, occ, dist, global_start=True)
    assert s['converged'], s
    assert s['convergence_time_s'] < 60.0 and s['convergence_distance_m'] < 20.0
    # in the right place
    final = result.estimates[-1]
    assert np.hypot(*(final[:2] - POSE_AT_80S[:2])) < 0.5
    assert abs(wrap_angle(final[2] - POSE_AT_80S[2])) < 0.15
    # after convergence most beams end on a wall of the map; a wrong pose gets far fewer
    assert s['near_wall_share'] > 0.8
    wrong = summarize(result._replace(estimates=result.estimates + [2.0, 1.0, 0.5]), log, occ, dist,
                      global_start=False)
    assert wrong['near_wall_share'] < 0.45
    # the estimate's cluster holds the weight and is tight (0.37 m: after the lost regime, amcl's weighting,
    # 1 + sum pz^3, leaves the cloud longer along the corridor than the tempered product did, 0.2 m)
    assert result.cloud_std[0] > 10.0 and result.cluster_weight[-1] > 0.9 and result.cluster_std[-1] < 0.5


def test_kld_sampling_shrinks_the_cloud_after_global_localization(run):
    # amcl's behaviour: once the particles gather around one pose, KLD-sampling needs far fewer of them.
    # The filter leaves its lost regime (tempered weights, max_particles kept) when one cluster is left:
    # in this corridor the cloud never passes amcl's `converged` test (every particle within 0.5 m of the
    # mean; 99.9 % are within 1-2 m along the corridor).
    _, _, config, result, _ = run
    assert result.n_particles[0] == config.max_particles
    tail = result.n_particles[-len(result.n_particles) // 4:]     # the last 20 s
    assert tail.max() < config.max_particles // 2, tail[-10:]      # 5200-6800 of 20000 over 8 seeds
