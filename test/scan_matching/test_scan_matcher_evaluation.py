"""Evaluation helpers: the lap trajectory, relative pose errors, CARMEN odometry increments as the tool takes them."""
import gzip

import numpy as np

from project4.datasets.carmen import load_carmen
from project4.geometry import compose, relative
from project4.scan_matching.evaluation import loop_trajectory, relative_pose_error


def test_loop_trajectory_constant_speed_and_tangent_heading():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, -10.0], [0.0, -10.0]])
    tr = loop_trajectory(square, speed=2.0, rate=10.0)
    steps = np.hypot(*np.diff(tr.poses[:, :2], axis=0).T)
    assert np.allclose(steps[steps > 0.19], 0.2, atol=1e-6)        # 0.2 m per sample on the straights
    assert abs(tr.poses[10, 2]) < 1e-9                              # along +x at first
    assert abs(tr.poses[75, 2] + np.pi / 2) < 1e-9                  # then down -y (clockwise)
    assert abs(tr.times[-1] - 20.0) < 0.11                          # 40 m at 2 m/s


def test_relative_pose_error_sees_a_heading_bias():
    ref = np.array([[k * 0.5, 0.0, 0.0] for k in range(61)])         # 30 m straight
    trans, head = relative_pose_error(ref, ref.copy(), 10.0)
    assert np.allclose(trans, 0.0) and np.allclose(head, 0.0)
    est = [np.zeros(3)]
    for _ in range(60):                                              # 0.1 deg too much turn per 0.5 m
        est.append(compose(est[-1], [0.5, 0.0, np.radians(0.1)]))
    trans, head = relative_pose_error(ref, np.array(est), 10.0)
    assert np.allclose(head, 2.0, atol=1e-6)                          # 20 steps x 0.1 deg per 10 m
    assert np.all(trans > 0.5)


def test_carmen_reader_odometry_increments(tmp_path):
    ranges = ' '.join(['2.0'] * 180)
    lines = ['PARAM robot_frontlaser_offset 0.0 nohost 0',
             'ODOM 5 5 5 0 0 0 0.5 h 0.5',
             f'FLASER 180 {ranges} 1.0 2.0 0.0 1.0 2.0 0.0 1.0 h 1.0',
             'ODOM 1.0 2.0 0.0 0 0 0 1.0 h 1.0',
             'ODOM 1.5 2.1 0.1 0 0 0 2.0 h 2.0',
             f'FLASER 180 {ranges} 1.4 2.0 0.1 1.4 2.0 0.1 2.0 h 2.0']
    path = tmp_path / 'tiny.log.gz'
    with gzip.open(path, 'wt') as f:
        f.write('\n'.join(lines) + '\n')
    c = load_carmen(str(path))
    log = c.log
    assert log.times.tolist() == [1.0, 2.0]
    np.testing.assert_allclose(relative(log.odom_poses[0], log.odom_poses[1]), [0.5, 0.1, 0.1], atol=1e-12)
    np.testing.assert_allclose(c.reference[1], [1.4, 2.0, 0.1])
    assert log.beam_count == 180 and abs(log.angles[0] + np.pi / 2 - np.pi / 360) < 1e-12   # centred 1 deg beams
