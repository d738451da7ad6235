#!/usr/bin/env python3
"""rostest node: publish the static tf base_link -> laser and synthetic LaserScans of a room while the base
drives 1 m along +x (plus one malformed scan); check tf odom -> base_link, /odom and /pose2D."""
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose2D, TransformStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_msgs.msg import String

from project4.geometry import compose
from project4.maps import OccupancyMap
from project4.ros.conversions import transform_to_array
from project4.sim.lidar import Lidar, LidarModel, RayCaster
from project4.testing import seeded_rng

B2L = np.array([0.265, 0.0, 0.0])
STEP = 0.025           # [m] per scan
RATE = 20.0            # [Hz]
SCANS = 41             # 1 m


def room_caster(res=0.05):
    data = np.full((120, 160), 100, dtype=np.int8)       # 8 m x 6 m, 0.2 m walls, two boxes
    data[4:-4, 4:-4] = 0
    data[20:28, 100:112] = 100
    data[80:98, 24:30] = 100
    return RayCaster.from_map(OccupancyMap(data, res, (0.0, 0.0, 0.0)))


class ScanMatcherCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('scan_matcher_check')
        cls.odoms, cls.poses, cls.diags = [], [], []
        rospy.Subscriber('/odom', Odometry, cls.odoms.append)
        rospy.Subscriber('/pose2D', Pose2D, cls.poses.append)
        rospy.Subscriber('/laser_scan_matcher/diagnostics', String, cls.diags.append)
        cls.scan_pub = rospy.Publisher('/scan', LaserScan, queue_size=50)
        static = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = 'base_link', 'laser'
        t.transform.translation.x, t.transform.translation.z = B2L[0], 0.075
        t.transform.rotation.w = 1.0
        static.sendTransform(t)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while cls.scan_pub.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        cls.drive()

    @classmethod
    def scan_msg(cls, ranges, model):
        msg = LaserScan()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = 'laser'
        msg.angle_min, msg.angle_max = model.angle_min, model.angle_max
        msg.angle_increment = model.angle_increment
        msg.range_min, msg.range_max = model.range_min, model.range_max
        msg.ranges = ranges.tolist()
        return msg

    @classmethod
    def drive(cls):
        model = LidarModel(range_noise_std=0.01)
        lidar = Lidar(room_caster(), model)
        rng = seeded_rng(1)
        start = np.array([2.0, 2.5, 0.1])
        rate = rospy.Rate(RATE)
        # Hold still until the node answers: on a loaded machine its tf (base_link -> laser) can arrive late,
        # and scans before that are skipped, which would shorten the measured drive.
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while not cls.odoms and rospy.Time.now() < deadline:
            cls.scan_pub.publish(cls.scan_msg(lidar.scan(compose(start, B2L), rng), model))
            rate.sleep()
        for k in range(SCANS):
            if k == 20:   # malformed: a different beam count, NaNs: the node must warn and go on
                bad = np.full(100, np.nan, dtype=np.float32)
                cls.scan_pub.publish(cls.scan_msg(bad, model))
                rate.sleep()
            base = compose(start, np.array([STEP * k, 0.0, 0.0]))
            cls.scan_pub.publish(cls.scan_msg(lidar.scan(compose(base, B2L), rng), model))
            rate.sleep()
        rospy.sleep(1.5)

    def test_odom_message(self):
        self.assertGreater(len(self.odoms), SCANS // 2)
        last = self.odoms[-1]
        self.assertEqual(last.header.frame_id, 'odom')
        self.assertEqual(last.child_frame_id, 'base_link')
        self.assertAlmostEqual(last.pose.pose.position.x, STEP * (SCANS - 1), delta=0.05)
        self.assertAlmostEqual(last.pose.pose.position.y, 0.0, delta=0.05)
        self.assertAlmostEqual(last.twist.twist.linear.x, STEP * RATE, delta=0.2)
        self.assertGreater(last.pose.covariance[0], 0.0)

    def test_tf_odom_to_base_link(self):
        tf = self.tf_buffer.lookup_transform('odom', 'base_link', rospy.Time(0), rospy.Duration(5.0))
        xyt = transform_to_array(tf)
        self.assertAlmostEqual(xyt[0], STEP * (SCANS - 1), delta=0.05)
        self.assertAlmostEqual(xyt[2], 0.0, delta=0.02)

    def test_pose2d_and_diagnostics(self):
        self.assertGreater(len(self.poses), SCANS // 2)
        self.assertAlmostEqual(self.poses[-1].x, STEP * (SCANS - 1), delta=0.05)
        self.assertTrue(self.diags, 'no ~diagnostics message')
        self.assertIn('reinitialisations=', self.diags[-1].data)


if __name__ == '__main__':
    rostest.rosrun('project4', 'scan_matcher_check', ScanMatcherCheck)
