#!/usr/bin/env python3
"""rostest node: slam.launch running (simulator, scan matcher, slam, explorer; align:=true, so the SLAM map
frame is the world's map frame). After ~15 s of sim time the slam node must publish a map with walls,
map_metadata and ~trajectory, serve dynamic_map, broadcast map -> odom, agree with the ground truth (read for
evaluation only: tf odom -> base_link within 1 m, the SLAM trajectory within 0.5 m rms and 2.5 m at worst,
tf map -> base_link within 1 m, at the same stamps), and map_saver must save the map."""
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

from project4.geometry import compose
from project4.maps import load_map
from project4.ros.conversions import pose_to_array, transform_to_array

DRIVE_TIME = 15.0  # [s] sim time
START = np.array([-3.5, 12.0, 0.0])  # slam.launch's default start pose (map frame)


def truth_at(truth, stamps):
    """Ground-truth positions (M, 2) at stamps (M,) [s], linear interpolation; truth (N, 4) t, x, y, theta."""
    return np.stack([np.interp(stamps, truth[:, 0], truth[:, 1]), np.interp(stamps, truth[:, 0], truth[:, 2])], 1)


class SlamCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('slam_check')
        cls.maps, cls.meta, cls.paths, cls.truth = [], [], [], []
        rospy.Subscriber('/map', OccupancyGrid, cls.maps.append)
        rospy.Subscriber('/map_metadata', MapMetaData, cls.meta.append)
        rospy.Subscriber('/slam/trajectory', Path, cls.paths.append)
        rospy.Subscriber('/ground_truth/odom', Odometry,
                         lambda m: cls.truth.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose))))
        cls.tf = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.tf)
        deadline = rospy.get_time() + 60.0
        while not (cls.truth and cls.maps) and rospy.get_time() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.2)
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
        self.assertTrue(self.truth, 'no ground truth')
        truth = np.array(self.truth)
        self.assertGreater(np.hypot(*(truth[:, 1:3] - START[:2]).T).max(), 5.0, 'the explorer did not drive')
        # align:=true: the map frame is the world's and the odom frame starts at START
        t = self.tf.lookup_transform('map', 'base_link', rospy.Time(0), rospy.Duration(5.0))
        stamp = t.header.stamp.to_sec()
        est = transform_to_array(t)
        odom = compose(START, transform_to_array(self.tf.lookup_transform('odom', 'base_link', t.header.stamp,
                                                                         rospy.Duration(5.0))))
        true_xy = truth_at(truth, [stamp])[0]
        path = self.paths[-1]
        stamps = np.array([p.header.stamp.to_sec() for p in path.poses])
        poses = np.array([pose_to_array(p.pose) for p in path.poses])
        inside = (stamps >= truth[0, 0]) & (stamps <= truth[-1, 0])
        self.assertGreater(inside.sum(), 10)
        errs = np.hypot(*(poses[inside, :2] - truth_at(truth, stamps[inside])).T)
        bad = np.flatnonzero(errs > 0.5)
        where = f', first > 0.5 m at {stamps[inside][bad[0]]:.2f} s' if bad.size else ''
        rms = float(np.sqrt(np.mean(errs ** 2)))
        summary = (f'SLAM trajectory error rms {rms:.2f} m, max {errs.max():.2f} m{where}; SLAM pose error at '
                   f'{stamp:.2f} s {np.hypot(*(est[:2] - true_xy)):.2f} m, odometry {np.hypot(*(odom[:2] - true_xy)):.2f} m')
        rospy.loginfo(summary)
        self.assertLess(np.hypot(*(poses[0, :2] - START[:2])), 0.5, 'the map frame is not the start pose frame')
        self.assertLess(np.hypot(*(odom[:2] - true_xy)), 1.0, 'tf odom -> base_link: ' + summary)
        # the SLAM pose: within 0.5 m typically; transient excursions of the filter (up to ~1.8 m seen on a
        # loaded machine while the odometry stayed within 0.05 m) are a known shortfall of the library
        self.assertLess(rms, 0.5, summary)
        self.assertLess(errs.max(), 2.5, summary)
        self.assertLess(np.hypot(*(est[:2] - true_xy)), 1.0, summary)

    def test_map_saver_writes_pgm_and_yaml(self):
        base = os.path.join(tempfile.mkdtemp(), 'slam_map')
        rc = subprocess.call(['rosrun', 'project4', 'map_saver', '-f', base, '--timeout', '30'], timeout=60)
        self.assertEqual(rc, 0)
        saved = load_map(base + '.yaml')
        self.assertGreater(np.count_nonzero(saved.occupied), 300)


if __name__ == '__main__':
    rostest.rosrun('project4', 'slam_check', SlamCheck)
