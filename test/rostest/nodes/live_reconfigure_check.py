#!/usr/bin/env python3
"""rostest node: dynamic_reconfigure changes amcl's and slam_main's parameters mid-lap; each change takes effect
and amcl keeps tracking (live_reconfigure.test)."""
import json
import threading
import time
import unittest

import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread)
import numpy as np
import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String, UInt32

from project4.evaluation.fault_drill import amcl_errors
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
CHANGE_AFTER = 8.0      # [m] driven before the change
AMCL_CHANGE = {'min_particles': 200, 'max_particles': 300, 'laser_sigma_hit': 0.15}
MAIN_CHANGE = {'v_max': 2.5}
SETTLE = 1.0            # [s ROS time] after the change: an update and a resampling have come
TRACK_TOL = 0.2         # [m] amcl_pose against ground truth after the change, 95th percentile
LOST_TOL = 0.5          # [m] ... and at most: a filter that kept tracking (max measured over 13 runs:
#                          0.06-0.36 m, a transient while the cloud shrinks to 300 particles)
HANG_GUARD = 240.0      # [s wall] the whole scenario (about 60 s idle)


class LiveReconfigure(unittest.TestCase):
    def test_changes_take_effect_mid_lap(self):
        rospy.init_node('live_reconfigure_check')
        lock = threading.Lock()
        truth, poses, clouds, commands = [], [], [], []
        got = {'result': None, 'collisions': 0}

        def on_truth(m):
            with lock:
                truth.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose)))

        def on_pose(m):
            with lock:
                poses.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose)))

        def on_cloud(m):
            with lock:
                clouds.append((m.header.stamp.to_sec(), len(m.poses)))

        def on_cmd(m):
            with lock:
                commands.append((rospy.get_time(), m.drive.speed))

        rospy.Subscriber('/ground_truth/odom', Odometry, on_truth, queue_size=200)
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, on_pose, queue_size=200)
        rospy.Subscriber('/particlecloud', PoseArray, on_cloud, queue_size=20)
        rospy.Subscriber(DRIVE_TOPIC, AckermannDriveStamped, on_cmd, queue_size=200)
        rospy.Subscriber('/slam_main/result', String, lambda m: got.__setitem__('result', json.loads(m.data)))
        rospy.Subscriber('/simulator/collisions', UInt32, lambda m: got.__setitem__('collisions', m.data))
        end = time.monotonic() + HANG_GUARD
        amcl = Client('/amcl', timeout=120.0)
        main = Client('/slam_main', timeout=120.0)
        self.assertEqual(amcl.get_configuration(timeout=10.0)['max_particles'], 2000)   # config/localization.yaml

        def driven():
            with lock:
                xy = np.array(truth)[:, 1:3] if len(truth) > 1 else np.zeros((1, 2))
            return float(np.hypot(*np.diff(xy, axis=0).T).sum())

        while driven() < CHANGE_AFTER and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.05)
        self.assertGreaterEqual(driven(), CHANGE_AFTER, 'the car never drove')
        refused = amcl.update_configuration({'max_particles': 50})      # below min_particles 500: refused
        self.assertEqual(refused['max_particles'], 2000)
        t_change = rospy.get_time()
        done = amcl.update_configuration(AMCL_CHANGE)
        for name, value in AMCL_CHANGE.items():
            self.assertEqual(done[name], value)
        self.assertEqual(main.update_configuration(MAIN_CHANGE)['v_max'], MAIN_CHANGE['v_max'])
        self.assertEqual(rospy.get_param('/amcl/max_particles'), 300)

        while got['result'] is None and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.2)
        with lock:
            tr, ps, cl, cmds = np.array(truth), np.array(poses), np.array(clouds), np.array(commands)
        before = cl[cl[:, 0] < t_change, 1]
        after = cl[cl[:, 0] > t_change + SETTLE, 1]
        self.assertGreater(len(after), 3, 'no particle cloud after the change')
        self.assertGreater(before.max(), AMCL_CHANGE['max_particles'])
        self.assertLessEqual(after.max(), AMCL_CHANGE['max_particles'])
        err = amcl_errors(tr, ps, t_change)      # against the ground truth interpolated at each pose's stamp
        self.assertGreater(len(err), 100)
        fast_after = cmds[cmds[:, 0] > t_change + SETTLE, 1]
        result = got['result']
        print(f'cloud up to {int(before.max())} particles before, {int(after.max())} after; amcl error after the '
              f'change up to {err.max():.3f} m (median {np.median(err):.3f} m, 95 % {np.percentile(err, 95):.3f} m) over {len(err)} poses; commands after '
              f'up to {fast_after.max():.2f} m/s; result {json.dumps(result)}', flush=True)
        self.assertLess(np.percentile(err, 95), TRACK_TOL, 'amcl tracked poorly after the change')
        self.assertLess(err.max(), LOST_TOL, 'amcl lost track after the change')
        self.assertLessEqual(fast_after.max(), MAIN_CHANGE['v_max'] + 1e-6)
        self.assertIsNotNone(result, 'slam_main did not finish')
        self.assertEqual(result['laps_completed'], 1)
        self.assertEqual(got['collisions'], 0)


if __name__ == '__main__':
    rostest.rosrun('project4', 'live_reconfigure_check', LiveReconfigure)
