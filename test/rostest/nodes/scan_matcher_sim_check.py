#!/usr/bin/env python3
"""rostest node: with the simulator and laser_scan_matcher running, drive the car 4 s along the top straight
and check that the motion on /odom matches /ground_truth/odom (ground truth read for evaluation only)."""
import unittest

import numpy as np
import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String

from project4.geometry import relative
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'


class ScanMatcherSimCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('scan_matcher_sim_check')
        cls.odom, cls.truth, cls.diags = [], [], []
        rospy.Subscriber('/odom', Odometry, lambda m: cls.odom.append(pose_to_array(m.pose.pose)))
        rospy.Subscriber('/ground_truth/odom', Odometry, lambda m: cls.truth.append(pose_to_array(m.pose.pose)))
        rospy.Subscriber('/laser_scan_matcher/diagnostics', String, lambda m: cls.diags.append(m.data))
        drive = rospy.Publisher(DRIVE_TOPIC, AckermannDriveStamped, queue_size=1)
        deadline = rospy.Time.now() + rospy.Duration(60.0)
        while not (cls.odom and cls.truth) and rospy.Time.now() < deadline:
            rospy.sleep(0.1)
        cls.start = (cls.odom[-1], cls.truth[-1]) if cls.odom and cls.truth else None
        t0 = rospy.get_time()
        rate = rospy.Rate(20)
        while rospy.get_time() - t0 < 4.0 and not rospy.is_shutdown():
            cmd = AckermannDriveStamped()
            cmd.drive.speed, cmd.drive.steering_angle = 1.5, 0.0
            drive.publish(cmd)
            rate.sleep()
        drive.publish(AckermannDriveStamped())
        rospy.sleep(1.0)

    def test_odom_follows_ground_truth(self):
        self.assertIsNotNone(self.start, 'no /odom or /ground_truth/odom')
        moved_odom = relative(self.start[0], self.odom[-1])
        moved_truth = relative(self.start[1], self.truth[-1])
        self.assertGreater(np.hypot(*moved_truth[:2]), 3.0, 'the car did not drive')
        self.assertLess(np.hypot(*(moved_odom[:2] - moved_truth[:2])), 0.1)
        self.assertLess(abs(moved_odom[2] - moved_truth[2]), np.radians(2.0))
        self.assertTrue(self.diags and 'matched=' in self.diags[-1], 'no ~diagnostics')
        imu_used = int(self.diags[-1].split('imu_predictions=')[1].split()[0])
        self.assertGreater(imu_used, 50, f'the /imu remap does not reach the matcher: {self.diags[-1]}')


if __name__ == '__main__':
    rostest.rosrun('project4', 'scan_matcher_sim_check', ScanMatcherSimCheck)
