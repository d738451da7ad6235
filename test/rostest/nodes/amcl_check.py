#!/usr/bin/env python3
"""rostest for the amcl node's wiring: a synthetic drive (scans + tf odom -> base_link) on the served map.

Phase 1: the car drives along the top straight of the course map at 0.8 m/s; scans are cast on the map
(project4.localization.raycast) at 20 Hz and tf odom -> base_link is published at each scan's stamp
(odom frame = the start pose). amcl starts 0.2 m / 0.1 rad off; amcl_pose must come within 0.12 m of
the truth and tf map -> odom must exist; an initial pose stamped 0.5 s in the past must be moved on by
the odometry since.
Phase 2: bad input (NaN-only scans, empty scans, a changed range count, a NaN angle_increment, scans
whose stamps jump back 10 s, a scan without tf); then good scans again: the node must keep publishing
amcl_pose, answer set_map (refusing an initial pose in the wrong frame) and its other services.
"""
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.srv import GetMap, SetMap, SetMapRequest
from sensor_msgs.msg import LaserScan
from std_srvs.srv import Empty

from project4.geometry import compose, inverse
from project4.sim.lidar import RayCaster
from project4.maps import load_map
from project4.ros.conversions import array_to_pose, array_to_transform, covariance_3x3_to_6x6, pose_to_array
from project4.testing import seeded_rng

START = np.array([-3.0, 12.0, 0.0])
LASER = np.array([0.265, 0.0, 0.0])
N_BEAMS = 541
ANGLE_MIN, ANGLE_MAX = -2.356194, 2.356194


class AmclCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('amcl_check')
        # Scans from the exact wall geometry (the simulator's caster), not AMCL's own grid view.
        cls.caster = RayCaster.from_map(load_map(rospy.get_param('~map')))
        cls.scan_pub = rospy.Publisher('/scan', LaserScan, queue_size=5)
        cls.tf = tf2_ros.TransformBroadcaster()
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.poses = []
        cls.lock = threading.Lock()
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, cls.on_pose)
        cls.initial_pub = rospy.Publisher('/initialpose', PoseWithCovarianceStamped, queue_size=1)
        cls.rng = seeded_rng(0)
        cls.truth = START.copy()

    @classmethod
    def on_pose(cls, msg):
        with cls.lock:
            cls.poses.append((msg.header.stamp.to_sec(), pose_to_array(msg.pose.pose)))

    def scan_msg(self, pose, stamp, ranges=None):
        msg = LaserScan()
        msg.header.stamp = stamp
        msg.header.frame_id = 'laser'
        msg.angle_min, msg.angle_max = ANGLE_MIN, ANGLE_MAX
        msg.angle_increment = (ANGLE_MAX - ANGLE_MIN) / (N_BEAMS - 1)
        msg.range_min, msg.range_max = 0.1, 10.0
        if ranges is None:
            lp = compose(pose, LASER)
            angles = ANGLE_MIN + msg.angle_increment * np.arange(N_BEAMS)
            r = self.caster.cast_rays(lp[:2], lp[2] + angles, 10.0) + 0.01 * self.rng.standard_normal(N_BEAMS)
            r[r >= 10.0] = np.inf
            ranges = r
        msg.ranges = [float(v) for v in ranges]
        return msg

    def send(self, stamp, ranges=None, tf=True, angle_increment=None):
        odom = compose(inverse(START), self.truth)
        if tf:
            self.tf.sendTransform(array_to_transform(odom, 'odom', 'base_link', stamp))
            rospy.sleep(0.005)
        msg = self.scan_msg(self.truth, stamp, ranges)
        if angle_increment is not None:
            msg.angle_increment = angle_increment
        self.scan_pub.publish(msg)

    def drive(self, seconds, speed=0.8, rate=20.0):
        for _ in range(int(seconds * rate)):
            if rospy.is_shutdown():
                return
            if self.truth[0] < 3.0:     # stay in the top straight (5.6 m of driving in all)
                self.truth = compose(self.truth, np.array([speed / rate, 0.0, 0.0]))
            self.send(rospy.Time.now())
            rospy.sleep(1.0 / rate)

    def latest_error(self):
        with self.lock:
            if not self.poses:
                return None
            _, p = self.poses[-1]
        return float(np.hypot(*(p[:2] - self.truth[:2])))

    def test_wiring_and_bad_input(self):
        deadline = rospy.Time.now() + rospy.Duration(30.0)
        while not rospy.is_shutdown() and self.scan_pub.get_num_connections() == 0:
            self.assertLess(rospy.Time.now(), deadline, 'amcl never subscribed to /scan')
            rospy.sleep(0.1)
        self.drive(4.0)
        err = self.latest_error()
        self.assertIsNotNone(err, 'no amcl_pose received')
        self.assertLess(err, 0.12, f'amcl_pose {err:.3f} m from the truth')
        t = self.buffer.lookup_transform('map', 'odom', rospy.Time(0), rospy.Duration(2.0))
        map_odom = np.array([t.transform.translation.x, t.transform.translation.y])
        self.assertLess(np.hypot(*(map_odom - START[:2])), 0.15)

        # an initial pose stamped 0.5 s ago (rviz stamps it at the click): amcl moves it on by the odometry
        # driven since (0.4 m), as ROS amcl does
        then, truth_then = rospy.Time.now(), self.truth.copy()
        self.send(then)
        self.drive(0.5)
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id, msg.header.stamp = 'map', then
        msg.pose.pose = array_to_pose(truth_then)
        msg.pose.covariance = covariance_3x3_to_6x6(np.diag([0.02 ** 2, 0.02 ** 2, 0.01 ** 2]))
        deadline = rospy.Time.now() + rospy.Duration(5.0)
        while not rospy.is_shutdown() and self.initial_pub.get_num_connections() == 0:
            self.assertLess(rospy.Time.now(), deadline, 'amcl never subscribed to /initialpose')
            rospy.sleep(0.05)
        self.initial_pub.publish(msg)
        for _ in range(10):                     # standing still: the laser barely moves a cloud this tight
            rospy.sleep(0.05)
            self.send(rospy.Time.now())
        err = self.latest_error()
        self.assertLess(err, 0.1, f'amcl_pose {err:.3f} m from the truth after an initial pose from 0.5 s ago')

        # phase 2: bad input
        for _ in range(5):
            self.send(rospy.Time.now(), ranges=[float('nan')] * N_BEAMS)
            rospy.sleep(0.05)
            self.send(rospy.Time.now(), ranges=[])
            rospy.sleep(0.05)
            self.send(rospy.Time.now(), ranges=np.full(100, 3.0))
            rospy.sleep(0.05)
            self.send(rospy.Time.now(), angle_increment=float('nan'))
            rospy.sleep(0.05)
        for k in range(5):                      # time going backwards (a bag looping)
            self.send(rospy.Time.now() - rospy.Duration(10.0 - 0.05 * k))
            rospy.sleep(0.05)
        self.send(rospy.Time.now() + rospy.Duration(5.0), tf=False)   # no tf for this stamp
        with self.lock:
            n_before = len(self.poses)
        self.drive(3.0)
        with self.lock:
            n_after = len(self.poses)
        self.assertGreater(n_after, n_before + 10, 'amcl stopped publishing after bad input')
        self.assertLess(self.latest_error(), 0.2)   # no motion lost to the time jumps
        # set_map: the served map again, with an initial pose at the truth (and one in a wrong frame: refused)
        rospy.wait_for_service('/set_map', timeout=5.0)
        req = SetMapRequest()
        req.map = rospy.ServiceProxy('/static_map', GetMap)().map
        req.initial_pose.header.frame_id, req.initial_pose.header.stamp = 'odom', rospy.Time.now()
        req.initial_pose.pose.pose = array_to_pose(self.truth)
        req.initial_pose.pose.covariance = covariance_3x3_to_6x6(np.diag([0.02 ** 2, 0.02 ** 2, 0.01 ** 2]))
        self.assertFalse(rospy.ServiceProxy('/set_map', SetMap)(req).success)
        req.initial_pose.header.frame_id = 'map'
        self.assertTrue(rospy.ServiceProxy('/set_map', SetMap)(req).success)
        self.drive(0.5)
        self.assertLess(self.latest_error(), 0.1, 'amcl_pose off the truth after set_map')
        for name in ('/request_nomotion_update', '/global_localization'):
            rospy.wait_for_service(name, timeout=5.0)
            rospy.ServiceProxy(name, Empty)()


if __name__ == '__main__':
    rostest.rosrun('project4', 'amcl_check', AmclCheck, sys.argv)
