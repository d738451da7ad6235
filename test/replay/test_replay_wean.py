"""Global localization on a slice of CMU Wean Hall robotdata1 through the AMCL library (the node's code)."""
import os

import numpy as np
import pytest

from project4.datasets.cmu_wean import read_wean_log, read_wean_map
from project4.evaluation.replay import WEAN_PARAMS, make_config, replay_log, summarize
from project4.maps import distance_to_obstacles

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..', 'shared', 'data', 'logs',
                    'cmu_wean')
pytestmark = pytest.mark.skipif(not os.path.isdir(DATA), reason=f'no Wean Hall data at {DATA}')


@pytest.fixture(scope='module')
def wean():
    return read_wean_map(os.path.join(DATA, 'wean.dat.gz'))


def test_global_localization_on_a_slice_converges_onto_the_walls(wean):
    # the first 80 s (about 24 m of driving) from a uniform start over the whole map (~480 m^2 free);
    # with 20000 particles, seeds 0-5 all converge here, after 35-71 s
    log = read_wean_log(os.path.join(DATA, 'robotdata1.log.gz')).between(0.0, 80.0)
    config = make_config(WEAN_PARAMS)
    assert config.max_particles == 20000
    result = replay_log(log, wean, config, np.random.default_rng(0), initial='global')
    dist = distance_to_obstacles(wean)
    s = summarize(result, log, wean, dist, global_start=True, max_range=config.laser_max_range)
    assert s['converged'], s
    assert s['convergence_time_s'] < 75.0 and s['convergence_distance_m'] < 23.0
    # after convergence most beams end on a wall of the map; a wrong pose gets far fewer
    assert s['near_wall_share'] > 0.7
    wrong = summarize(result._replace(estimates=result.estimates + [2.0, 1.0, 0.5]), log, wean, dist,
                      global_start=False, max_range=config.laser_max_range)
    assert wrong['near_wall_share'] < 0.45
    # the cloud has shrunk from the whole map to a few thousand particles around the robot
    assert result.n_particles[0] == 20000 and result.n_particles[-1] < 3000
    assert result.cloud_std[0] > 10.0 and result.cloud_std[-1] < 0.3
