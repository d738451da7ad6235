"""The relation metric (Kuemmerle et al. 2009) on known answers, and on the corrected Intel log."""
import os

import numpy as np
import pytest

from data_paths import LOGS, needs
from project4.datasets.carmen import load_carmen, match_scans
from project4.datasets.errors import DatasetError
from project4.geometry import compose, relative, wrap_angle
from project4.mapping.relation_error import Relations, load_relations, poses_at, relation_error
from project4.testing import seeded_rng

BENCH = os.path.join(LOGS, 'slam_benchmark')


def walk(rng, n=60, dt=1.0):
    """A random planar path: times (n,) [s], poses (n, 3), its steps (n - 1, 3)."""
    steps = np.column_stack([rng.uniform(0.2, 1.0, n - 1), rng.normal(0.0, 0.05, n - 1),
                             rng.normal(0.0, 0.3, n - 1)])
    poses = np.zeros((n, 3))
    for k in range(1, n):      # chaining is sequential
        poses[k] = compose(poses[k - 1], steps[k - 1])
    return np.arange(n) * dt, poses, steps


def relations_of(times, poses, pairs):
    i, j = np.asarray(pairs).T
    return Relations(times[i], times[j], relative(poses[i], poses[j]))


def test_exact_trajectory_scores_zero_in_any_frame():
    times, poses, _ = walk(seeded_rng(1))
    rng = seeded_rng(2)
    pairs = np.column_stack([np.arange(59), np.arange(1, 60)])
    pairs = np.vstack([pairs, rng.integers(0, 60, (40, 2))])
    rel = relations_of(times, poses, pairs)
    moved = compose(np.array([5.0, -3.0, 2.0]), poses)       # the metric needs no alignment
    err = relation_error(rel, times, moved)
    assert err.relations == len(rel) and err.dropped == 0 and err.by_odometry == 0
    assert err.trans_mean < 1e-9 and err.rot_mean < 1e-7 and err.trans2_mean < 1e-12


def test_constant_error_per_step_gives_that_error_on_consecutive_relations():
    times, truth, steps = walk(seeded_rng(3))
    eps = np.array([0.03, -0.04, np.radians(0.5)])           # 5 cm and 0.5 deg too much in every step
    est = np.zeros_like(truth)
    for k in range(1, len(est)):
        est[k] = compose(est[k - 1], compose(steps[k - 1], eps))
    rel = relations_of(times, truth, np.column_stack([np.arange(59), np.arange(1, 60)]))
    err = relation_error(rel, times, est)
    assert err.relations == 59
    np.testing.assert_allclose(err.trans_errors, 0.05, atol=1e-9)
    np.testing.assert_allclose(err.rot_errors, 0.5, atol=1e-7)
    assert err.trans_std < 1e-9 and err.rot_std < 1e-7
    assert err.trans2_mean == pytest.approx(0.0025) and err.rot2_mean == pytest.approx(0.25)
    # two steps apart: e = (s1 + eps) + (s2 + eps) against s1 + s2, by hand for one relation
    rel2 = relations_of(times, truth, [(10, 12)])
    want = relative(relative(truth[10], truth[12]), compose(compose(steps[10], eps), compose(steps[11], eps)))
    err2 = relation_error(rel2, times, est)
    assert err2.trans_mean == pytest.approx(np.hypot(want[0], want[1]), abs=1e-9)
    assert err2.rot_mean == pytest.approx(1.0, abs=1e-7)


def test_stamps_between_poses_are_moved_by_the_odometry():
    times, truth, _ = walk(seeded_rng(4), n=121, dt=0.5)
    odom = compose(np.array([1.0, 2.0, 0.7]), truth)         # exact odometry in its own frame
    sparse = np.arange(0, 121, 4)                            # trajectory every 2 s; relation stamps 0.5 s away
    pairs = [(k + 1, k + 5) for k in range(0, 112, 4)]
    rel = relations_of(times, truth, pairs)
    err = relation_error(rel, times[sparse], truth[sparse], times, odom)
    assert err.relations == len(pairs) and err.by_odometry == 2 * len(pairs)
    assert err.trans_mean < 1e-9 and err.rot_mean < 1e-7
    # without odometry these relations cannot be scored
    none = relation_error(rel, times[sparse], truth[sparse])
    assert none.relations == 0 and none.dropped == len(pairs) and np.isnan(none.trans_mean)
    # odometry sampled only at the trajectory's stamps and every other stamp: interpolated linearly between them
    k = pairs[0][0]                                          # odd: halfway between two odometry samples
    pose, found, by_odom = poses_at(times[sparse], truth[sparse], [times[k]], times[::2], odom[::2])
    half = 0.5 * (odom[k - 1] + odom[k + 1])
    half[2] = odom[k - 1, 2] + 0.5 * wrap_angle(odom[k + 1, 2] - odom[k - 1, 2])
    mid = compose(truth[k - 1], relative(odom[k - 1], half))
    assert found[0] and by_odom[0]
    np.testing.assert_allclose(pose[0], mid, atol=1e-9)


def test_relations_outside_the_trajectory_are_dropped_and_counted():
    times, truth, _ = walk(seeded_rng(5), n=40)
    rel = Relations(np.array([-5.0, 2.0, 38.0, 30.0, -0.05]), np.array([1.0, 3.0, 39.05, 45.0, 1.0]),
                    np.zeros((5, 3)))
    err = relation_error(rel, times, truth, times, truth)
    # before the start, after the end by 6 s: dropped; 0.05 s past an end is within max_dt: kept
    assert err.relations == 3 and err.dropped == 2
    np.testing.assert_array_equal(err.used, [False, True, True, False, True])


def test_load_relations_reads_the_benchmark_format(tmp_path):
    path = tmp_path / 'x.relations'
    path.write_text('# t1 t2 x y z roll pitch yaw\n10.5 11.5 0.3 -0.1 0 0 0 0.25\n\n11.5 13.0 1 2 0 0 0 -3.0\n')
    rel = load_relations(str(path))
    assert len(rel) == 2
    np.testing.assert_array_equal(rel.t1, [10.5, 11.5])
    np.testing.assert_array_equal(rel.motion, [[0.3, -0.1, 0.25], [1.0, 2.0, -3.0]])
    path.write_text('10.5 11.5 0.3 -0.1 0 0 0.25\n')
    with pytest.raises(DatasetError, match=':1: need 8 numbers'):
        load_relations(str(path))
    path.write_text('# nothing\n')
    with pytest.raises(DatasetError, match='no relations'):
        load_relations(str(path))


@needs(os.path.join(BENCH, 'intel.orig.bag'), os.path.join(BENCH, 'intel.relations'),
       os.path.join(LOGS, 'carmen', 'intel-corrected.log.gz'))
def test_corrected_intel_log_scores_like_gmapping_on_the_official_relations():
    from project4.datasets.rosbag2_scans import read_odometry, read_rosbag2_laser_log
    bag = os.path.join(BENCH, 'intel.orig.bag')
    raw = read_rosbag2_laser_log(bag)
    odom = read_odometry(bag)
    corrected = load_carmen(os.path.join(LOGS, 'carmen', 'intel-corrected.log.gz'), no_return=np.inf)
    stamps = raw.times[match_scans(corrected.log.ranges, raw.ranges)]
    relations = load_relations(os.path.join(BENCH, 'intel.relations'))
    err = relation_error(relations, stamps, corrected.reference, *odom)
    assert err.relations == 2984 and err.dropped == 0
    assert err.trans_mean == pytest.approx(0.069, abs=0.001)     # GMapping's published figure: 0.070
    assert 1.5 < err.rot_mean < 3.5
    # with the /odom message nearest in time instead of the odometry interpolated: issue 20's 0.067
    nearest = relation_error(relations, stamps, corrected.reference, *odom, odometry='nearest')
    assert nearest.trans_mean == pytest.approx(0.067, abs=0.001)
