"""Global localization on a slice of CMU Wean Hall robotdata1 through the AMCL library (the node's code)."""
import os

import numpy as np
import pytest

from project4.datasets.cmu_wean import read_wean_log, read_wean_map
from project4.evaluation.replay import (WEAN_LASER_OPTIONS, WEAN_PARAMS, make_config, replay_log,
                                        summarize)
from project4.geometry import wrap_angle
from project4.maps import distance_to_obstacles

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..', 'shared', 'data', 'logs',
                    'cmu_wean')
pytestmark = pytest.mark.skipif(not os.path.isdir(DATA), reason=f'no Wean Hall data at {DATA}')


@pytest.fixture(scope='module')
def wean():
    return read_wean_map(os.path.join(DATA, 'wean.dat.gz'))


# Where robotdata1's robot is 80 s into the log (map frame): the pose on which six global-localization
# runs (seeds 0-5, 40000 particles) agree to 0.15 m; a regression reference, not ground truth.
POSE_AT_80S = np.array([40.4, 39.5, 3.12])


def test_global_localization_on_a_slice_converges_onto_the_walls(wean):
    # the first 80 s (about 24 m of driving) from a uniform start over the whole map (~480 m^2 free)
    log = read_wean_log(os.path.join(DATA, 'robotdata1.log.gz')).between(0.0, 80.0)
    config = make_config(WEAN_PARAMS)
    assert config.max_particles == 40000
    result = replay_log(log, wean, config, np.random.default_rng(0), initial='global',
                        laser_options=WEAN_LASER_OPTIONS)
    dist = distance_to_obstacles(wean)
    s = summarize(result, log, wean, dist, global_start=True)
    assert s['converged'], s
    assert s['convergence_time_s'] < 60.0 and s['convergence_distance_m'] < 20.0
    # in the right place: the corridor is self-similar, so the share alone cannot tell a 6 m slip
    final = result.estimates[-1]
    assert np.hypot(*(final[:2] - POSE_AT_80S[:2])) < 0.5
    assert abs(wrap_angle(final[2] - POSE_AT_80S[2])) < 0.15
    # after convergence most beams end on a wall of the map; a wrong pose gets far fewer
    assert s['near_wall_share'] > 0.8
    wrong = summarize(result._replace(estimates=result.estimates + [2.0, 1.0, 0.5]), log, wean, dist,
                      global_start=False)
    assert wrong['near_wall_share'] < 0.45
    # the cloud has shrunk from the whole map to a few thousand particles around the robot
    assert result.n_particles[0] == 40000 and result.n_particles[-1] < 3000
    assert result.cloud_std[0] > 10.0 and result.cloud_std[-1] < 0.5
