#!/usr/bin/env python3
"""rostest node: slam.launch running (simulator, scan matcher, slam, explorer). After ~15 s of sim time the
slam node must publish a map with walls, map_metadata and ~trajectory, serve dynamic_map, broadcast
map -> odom, agree with the ground truth (read for evaluation only), and map_saver must save the map."""
import os
import subprocess
import tempfile
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from nav_msgs.msg import MapMetaData, OccupancyGrid, Odometry, Path
from nav_msgs.srv import GetMap

from project4.geometry import compose, relative
from project4.maps import load_map
from project4.ros.conversions import pose_to_array, transform_to_array

DRIVE_TIME = 15.0  # [s] sim time


class SlamCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('slam_check')
        cls.maps, cls.meta, cls.paths, cls.truth = [], [], [], []
        rospy.Subscriber('/map', OccupancyGrid, cls.maps.append)
        rospy.Subscriber('/map_metadata', MapMetaData, cls.meta.append)
        rospy.Subscriber('/slam/trajectory', Path, cls.paths.append)
        rospy.Subscriber('/ground_truth/odom', Odometry, lambda m: cls.truth.append(pose_to_array(m.pose.pose)))
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        deadline = rospy.get_time() + 60.0
        while not (cls.truth and cls.maps) and rospy.get_time() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.2)
        cls.truth0 = cls.truth[0] if cls.truth else None
        t0 = rospy.get_time()
        while rospy.get_time() - t0 < DRIVE_TIME and not rospy.is_shutdown():
            rospy.sleep(0.2)

    def test_map_topics_service_and_tf(self):
        self.assertTrue(self.maps, 'no /map')
        m = self.maps[-1]
        self.assertEqual(m.header.frame_id, 'map')
        data = np.asarray(m.data)
        self.assertGreater(np.count_nonzero(data == 100), 300, 'the map has hardly any walls')
        self.assertTrue(self.meta and self.meta[-1].resolution == m.info.resolution)
        self.assertTrue(self.paths and len(self.paths[-1].poses) >= 20, 'no ~trajectory')
        rospy.wait_for_service('/dynamic_map', 10.0)
        got = rospy.ServiceProxy('/dynamic_map', GetMap)().map
        self.assertGreaterEqual(len(got.data), len(m.data))

    def test_pose_follows_ground_truth(self):
        self.assertIsNotNone(self.truth0, 'no ground truth')
        t = self.tf.lookup_transform('map', 'base_link', rospy.Time(0), rospy.Duration(5.0))
        est = transform_to_array(t)
        moved = relative(self.truth0, self.truth[-1])
        self.assertGreater(np.hypot(*moved[:2]), 8.0, 'the explorer did not drive')
        # the map frame is the odom frame at the first scan, which started at the car's start pose
        lag = np.hypot(*(est[:2] - moved[:2]))
        self.assertLess(lag, 0.5, f'SLAM pose {est} vs true motion {moved}')

    def test_map_saver_writes_pgm_and_yaml(self):
        base = os.path.join(tempfile.mkdtemp(), 'slam_map')
        rc = subprocess.call(['rosrun', 'project4', 'map_saver', '-f', base, '--timeout', '30'], timeout=60)
        self.assertEqual(rc, 0)
        saved = load_map(base + '.yaml')
        self.assertGreater(np.count_nonzero(saved.occupied), 300)


if __name__ == '__main__':
    rostest.rosrun('project4', 'slam_check', SlamCheck)
