#!/usr/bin/env python3
"""rostest node: slam_main waits for a trusted pose at a mirror place, then laps (trusted_start.test)."""
import json
import threading
import time
import unittest

import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread)
import numpy as np
import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Pose2D, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String, UInt32
from std_srvs.srv import Empty

from project4.control.mission import MainConfig
from project4.control.pose_trust import pose_std
from project4.geometry import wrap_angle
from project4.maps.course_track import centerline
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
PUSH_SPEED = 1.0        # [m/s] the car carried along the centre line ...
PUSH_RATE = 40.0        # [Hz] ... in teleports this often
PUSH_MAX = 16.0         # [m] the scans tell this place from its mirror after 6-7 m
PUSH_LEAD = 0.1         # [m] the car is carried at most this far beyond where amcl's newest update saw it
POS_TOL, YAW_TOL = 0.25, 0.1       # [m], [rad]: a right pose
SURE_STD, WRONG = 0.5, 1.0         # [m]: a confident (std below) and wrong (error above) pose
HANG_GUARD = 480.0      # [s wall] for the whole scenario (about 90 s idle)


class TrustedStart(unittest.TestCase):
    def test_waits_for_a_trusted_pose_then_laps(self):
        rospy.init_node('trusted_start_check')
        lock = threading.Lock()
        truth, poses, commands = [], [], []
        got = {'result': None, 'collisions': 0}

        def on_truth(m):
            with lock:
                truth.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose)))

        def on_pose(m):
            with lock:
                poses.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose), *pose_std(m.pose.covariance)))

        def on_cmd(m):
            with lock:
                commands.append((rospy.get_time(), m.drive.speed))

        rospy.Subscriber('/ground_truth/odom', Odometry, on_truth, queue_size=200)
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, on_pose, queue_size=200)
        rospy.Subscriber(DRIVE_TOPIC, AckermannDriveStamped, on_cmd, queue_size=200)
        rospy.Subscriber('/slam_main/result', String, lambda m: got.__setitem__('result', json.loads(m.data)))
        rospy.Subscriber('/simulator/collisions', UInt32, lambda m: got.__setitem__('collisions', m.data))
        teleport = rospy.Publisher('/simulator/teleport', Pose2D, queue_size=10)
        end = time.monotonic() + HANG_GUARD
        rospy.wait_for_service('/global_localization', timeout=120.0)
        rospy.ServiceProxy('/global_localization', Empty)()
        t_global = rospy.get_time()
        while not truth and time.monotonic() < end:
            time.sleep(0.1)
        # carry the car along the centre line in the direction of travel until slam_main drives
        line = centerline(0.025)
        start = np.array(truth[-1][1:])
        k = int(np.argmin(np.hypot(*(line - start[:2]).T)))
        heading = np.arctan2(*(line[(k + 1) % len(line)] - line[k])[::-1])
        step = 1 if abs(wrap_angle(heading - start[2])) < np.pi / 2 else -1
        pushed, moving = 0.0, False
        carried = [(rospy.get_time(), 0.0)]   # (time [s], distance pushed [m]) of each teleport
        rate = rospy.Rate(PUSH_RATE)
        while pushed < PUSH_MAX and time.monotonic() < end and not rospy.is_shutdown():
            with lock:
                moving = any(t > t_global and s > 0.0 for t, s in commands)
                seen = poses[-1][0] if poses and poses[-1][0] > t_global else -np.inf
            if moving:
                break
            # amcl's evidence per metre, not per second: on a slower CPU it updates less often, so wait for it
            at_update = max((d for t, d in carried if t <= seen), default=0.0)
            if pushed >= at_update + PUSH_LEAD:
                rate.sleep()
                continue
            k = (k + step) % len(line)
            a, b = line[k], line[(k + step) % len(line)]
            teleport.publish(Pose2D(float(a[0]), float(a[1]), float(np.arctan2(b[1] - a[1], b[0] - a[0]))))
            pushed += 0.025
            carried.append((rospy.get_time(), pushed))
            rate.sleep()
        self.assertTrue(moving, f'slam_main never drove: amcl not trusted after {pushed:.1f} m')
        while got['result'] is None and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.2)
        with lock:
            tr, ps, cmds = np.array(truth), np.array(poses), np.array(commands)
        limits = MainConfig()
        # each amcl pose against ground truth at its stamp (the nearest sample within 0.05 s)
        idx = np.clip(np.searchsorted(tr[:, 0], ps[:, 0]), 1, len(tr) - 1)
        idx = np.where(np.abs(tr[idx - 1, 0] - ps[:, 0]) < np.abs(tr[idx, 0] - ps[:, 0]), idx - 1, idx)
        near = np.abs(tr[idx, 0] - ps[:, 0]) < 0.05
        err = np.hypot(ps[:, 1] - tr[idx, 1], ps[:, 2] - tr[idx, 2])
        yaw_err = np.abs(wrap_angle(ps[:, 3] - tr[idx, 3]))
        after = ps[:, 0] > t_global
        sure_wrong = near & after & (ps[:, 4] < SURE_STD) & (err > WRONG)
        self.assertEqual(int(sure_wrong.sum()), 0, f'{int(sure_wrong.sum())} confident and wrong amcl poses')
        trusted = near & after & (ps[:, 4] <= limits.max_pose_std_xy) & (ps[:, 5] <= limits.max_pose_std_yaw)
        self.assertTrue(trusted.any())
        first = int(np.argmax(trusted))
        self.assertLess(err[first], POS_TOL, 'the first trusted pose is wrong')
        self.assertLess(yaw_err[first], YAW_TOL)
        first_move = cmds[(cmds[:, 0] > t_global) & (cmds[:, 1] > 0.0), 0].min()
        self.assertGreaterEqual(first_move, ps[first, 0] - 0.1, 'slam_main drove before amcl was trusted')
        lap = ps[first:]
        print(f'pushed {pushed:.1f} m; first trusted pose {ps[first, 0] - t_global:.1f} s after global_localization, '
              f'{err[first]:.3f} m off; then std up to {lap[:, 4].max():.3f} m, {lap[:, 5].max():.3f} rad (median '
              f'{np.median(lap[:, 4]):.3f} m, {np.median(lap[:, 5]):.3f} rad), error up to {err[first:].max():.3f} m; '
              f'result {json.dumps(got["result"])}', flush=True)
        result = got['result']
        self.assertIsNotNone(result, 'slam_main did not finish')
        self.assertEqual(result['error'], '')
        self.assertEqual(result['laps_completed'], 1)
        self.assertEqual(got['collisions'], 0)


if __name__ == '__main__':
    rostest.rosrun('project4', 'trusted_start_check', TrustedStart)
