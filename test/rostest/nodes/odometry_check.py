#!/usr/bin/env python3
"""rostest node: feed the odometry node a 1 m straight drive (JointState + Imu, with a few bad messages)
and check /odom and the tf odom -> base_link."""
import math
import unittest

import rospy
import rostest
import tf2_ros
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from project4.ros.conversions import quaternion_to_yaw, transform_to_array

RADIUS = 0.05          # [m] the node's default wheel_radius
SPEED = 1.0            # [m/s]
GYRO_BIAS = 0.02       # [rad/s] the node must remove it (estimated while standing)


class OdometryCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('odometry_check')
        cls.odoms = []
        rospy.Subscriber('/odom', Odometry, cls.odoms.append)
        cls.joint_pub = rospy.Publisher('/wheel_encoders', JointState, queue_size=200)
        cls.imu_pub = rospy.Publisher('/imu', Imu, queue_size=200)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while (cls.joint_pub.get_num_connections() == 0 or cls.imu_pub.get_num_connections() == 0) \
                and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        cls.drive()

    @classmethod
    def joint(cls, stamp, angle, names=('rear_left_wheel', 'rear_right_wheel')):
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = list(names)
        msg.position = [angle] * len(names)
        msg.velocity = [SPEED / RADIUS] * len(names)
        return msg

    @classmethod
    def drive(cls):
        """0.5 s standing, 1 s at SPEED, 0.3 s standing; IMU at 100 Hz, encoders at 50 Hz."""
        rate = rospy.Rate(100)
        t0 = rospy.Time.now()
        k = 0
        while not rospy.is_shutdown():
            now = rospy.Time.now()
            t = (now - t0).to_sec()
            if t > 1.8:
                break
            distance = SPEED * min(max(t - 0.5, 0.0), 1.0)
            imu = Imu()
            imu.header.stamp = now
            imu.header.frame_id = 'base_link'
            imu.orientation_covariance[0] = -1.0
            imu.angular_velocity.z = GYRO_BIAS
            imu.linear_acceleration.z = 9.81
            cls.imu_pub.publish(imu)
            if k % 2 == 0:
                cls.joint_pub.publish(cls.joint(now, distance / RADIUS))
            if k == 61:                      # bad messages: a joint missing, then NaN; the node must go on
                cls.joint_pub.publish(cls.joint(now, 0.0, names=('rear_left_wheel',)))
                cls.joint_pub.publish(cls.joint(now, float('nan')))
            k += 1
            rate.sleep()
        # the final position once more, later, so the last /odom holds the end of the drive
        rospy.sleep(0.05)
        cls.joint_pub.publish(cls.joint(rospy.Time.now(), SPEED * 1.0 / RADIUS))
        deadline = rospy.Time.now() + rospy.Duration(5.0)
        while rospy.Time.now() < deadline and len(cls.odoms) < 50:
            rospy.sleep(0.05)
        rospy.sleep(0.3)

    def test_odom_pose_velocity_covariance(self):
        self.assertGreater(len(self.odoms), 50)
        last = self.odoms[-1]
        self.assertEqual(last.header.frame_id, 'odom')
        self.assertEqual(last.child_frame_id, 'base_link')
        self.assertAlmostEqual(last.pose.pose.position.x, 1.0, delta=0.01)
        self.assertAlmostEqual(last.pose.pose.position.y, 0.0, delta=0.01)
        self.assertAlmostEqual(quaternion_to_yaw(last.pose.pose.orientation), 0.0, delta=0.01)
        self.assertGreater(last.pose.covariance[0], 0.0)
        self.assertGreater(last.twist.covariance[0], 0.0)
        moving = [m.twist.twist.linear.x for m in self.odoms if 0.2 < m.pose.pose.position.x < 0.8]
        self.assertTrue(moving)
        self.assertTrue(all(abs(v - SPEED) < 0.2 for v in moving), moving[:10])
        stamps = [m.header.stamp.to_sec() for m in self.odoms]
        self.assertEqual(stamps, sorted(stamps))

    def test_tf_odom_to_base_link(self):
        tf = self.tf_buffer.lookup_transform('odom', 'base_link', rospy.Time(0), rospy.Duration(5.0))
        x, y, yaw = transform_to_array(tf)
        self.assertAlmostEqual(x, 1.0, delta=0.01)
        self.assertAlmostEqual(y, 0.0, delta=0.01)
        self.assertAlmostEqual(yaw, 0.0, delta=0.01)
        self.assertTrue(math.isfinite(x))


if __name__ == '__main__':
    rostest.rosrun('project4', 'odometry_check', OdometryCheck)
