"""Tracking the TurtleBot4 ROS 2 bag on its map from a rough initial pose, through the AMCL library."""
import os

import numpy as np
import pytest

from project4.datasets.rosbag2_scans import read_rosbag2_laser_log
from project4.evaluation.replay import (TURTLEBOT4_INITIAL_STD, TURTLEBOT4_PARAMS, make_config, replay_log,
                                        summarize)
from project4.maps import distance_to_obstacles, load_map
from project4.testing import seeded_rng
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs',
                    'turtlebot4_mac')
pytestmark = pytest.mark.skipif(not os.path.isdir(DATA), reason=missing_reason(DATA))


def test_tracking_the_first_seconds_keeps_beams_on_walls():
    log = read_rosbag2_laser_log(os.path.join(DATA, 'macfirst_floor_take_2'), t_end=30.0)
    occ = load_map(os.path.join(DATA, 'mac_1st_floor_final.yaml'))
    dist = distance_to_obstacles(occ)
    config = make_config(TURTLEBOT4_PARAMS, max_particles=1000, min_particles=300)
    # rough start: the first odometry pose read as a map pose (about 0.55 m off)
    initial = (log.odom_poses[0], np.diag(np.square(TURTLEBOT4_INITIAL_STD)))
    result = replay_log(log, occ, config, seeded_rng(2), initial=initial)
    s = summarize(result, log, occ, dist, global_start=False)
    assert s['filter_updates'] > 20
    assert s['near_wall_share'] > 0.75, s
    # once the robot has driven a while, every scan agrees with the map
    driving = log.times - log.times[0] > 15.0
    late = summarize(result._replace(times=result.times[driving], odom_poses=result.odom_poses[driving],
                                     estimates=result.estimates[driving], cloud_std=result.cloud_std[driving],
                                     n_particles=result.n_particles[driving], updated=result.updated[driving]),
                     log.take(driving), occ, dist, global_start=False)
    assert late['near_wall_share'] > 0.8 and late['near_wall_share_min_scan'] > 0.6
    # dead reckoning from the same rough start agrees with the map much less
    odom_only = summarize(result._replace(estimates=result.odom_poses), log, occ, dist, global_start=False)
    assert odom_only['near_wall_share'] < s['near_wall_share'] - 0.1


def test_two_rough_starts_end_at_the_same_pose():
    log = read_rosbag2_laser_log(os.path.join(DATA, 'macfirst_floor_take_2'), t_end=30.0)
    occ = load_map(os.path.join(DATA, 'mac_1st_floor_final.yaml'))
    config = make_config(TURTLEBOT4_PARAMS, max_particles=1000, min_particles=300)
    cov = np.diag(np.square(TURTLEBOT4_INITIAL_STD))
    ends = []
    for seed, offset in ((3, (0.0, 0.0, 0.0)), (4, (0.4, -0.3, 0.1))):
        r = replay_log(log, occ, config, seeded_rng(seed), initial=(log.odom_poses[0] + offset, cov))
        ends.append(r.estimates[-1])
    assert np.hypot(*(ends[0][:2] - ends[1][:2])) < 0.25 and abs(ends[0][2] - ends[1][2]) < 0.1
    # and both differ from dead reckoning from the start, which drifted by more than that
    drift = log.odom_poses[-1][:2] - ends[0][:2]
    assert np.hypot(*drift) > 0.5
