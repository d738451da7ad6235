#!/usr/bin/env python3
"""rostest node: simulator + laser_scan_matcher + amcl; drive 5 s along the top straight, then compare
/amcl_pose with /ground_truth/odom (ground truth read for evaluation only) and look up tf map -> odom."""
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry

from project4.geometry import wrap_angle
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'


class AmclSimCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('amcl_sim_check')
        cls.lock = threading.Lock()
        cls.truth, cls.errors = [], []
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        rospy.Subscriber('/ground_truth/odom', Odometry, cls.on_truth)
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, cls.on_pose)
        drive = rospy.Publisher(DRIVE_TOPIC, AckermannDriveStamped, queue_size=1)
        deadline = rospy.get_time() + 60.0
        while not (cls.truth and cls.errors) and rospy.get_time() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.1)
        cls.started = bool(cls.truth and cls.errors)
        t0 = rospy.get_time()
        rate = rospy.Rate(20)
        while cls.started and rospy.get_time() - t0 < 5.0 and not rospy.is_shutdown():
            cmd = AckermannDriveStamped()
            cmd.drive.speed, cmd.drive.steering_angle = 1.5, 0.0
            drive.publish(cmd)
            rate.sleep()
        drive.publish(AckermannDriveStamped())
        rospy.sleep(1.0)

    @classmethod
    def on_truth(cls, msg):
        with cls.lock:
            cls.truth.append((msg.header.stamp.to_sec(), pose_to_array(msg.pose.pose)))
            del cls.truth[:-400]

    @classmethod
    def on_pose(cls, msg):
        t = msg.header.stamp.to_sec()
        p = pose_to_array(msg.pose.pose)
        with cls.lock:
            if not cls.truth:
                return
            times = np.array([s for s, _ in cls.truth])
            k = int(np.argmin(np.abs(times - t)))
            if abs(times[k] - t) > 0.05:
                return
            q = cls.truth[k][1]
            cls.errors.append((t, float(np.hypot(*(p[:2] - q[:2]))), float(abs(wrap_angle(p[2] - q[2]))), q))

    def test_amcl_follows_ground_truth(self):
        self.assertTrue(self.started, 'no /ground_truth/odom or /amcl_pose within 60 s')
        with self.lock:
            errors = list(self.errors)
            moved = np.hypot(*(self.truth[-1][1][:2] - self.truth[0][1][:2]))
        self.assertGreater(moved, 3.0, 'the car did not drive')
        last = errors[-20:]
        print(f'amcl_sim: {len(errors)} poses; last 20: max position error {max(e[1] for e in last):.3f} m, '
              f'max yaw error {np.degrees(max(e[2] for e in last)):.2f} deg; over the drive: position RMSE '
              f'{np.sqrt(np.mean([e[1] ** 2 for e in errors])):.3f} m', flush=True)
        self.assertGreaterEqual(len(errors), 40, 'too few amcl_pose messages')
        self.assertLess(max(e[1] for e in last), 0.15, f'position errors {[round(e[1], 3) for e in last]}')
        self.assertLess(max(e[2] for e in last), 0.05)
        t = self.buffer.lookup_transform('map', 'odom', rospy.Time(0), rospy.Duration(2.0))
        self.assertEqual(t.header.frame_id, 'map')


if __name__ == '__main__':
    rostest.rosrun('project4', 'amcl_sim_check', AmclSimCheck)
