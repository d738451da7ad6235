#!/usr/bin/env python3
"""rostest node: the depth camera, ground_detection and ground_mapper wired together (ground.test)."""
import sys
import threading
import unittest

import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread)
import numpy as np
import rospy
import rostest
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import CameraInfo, Image, LaserScan
from std_msgs.msg import Float32MultiArray

from project4.ros.camera_conversions import image_to_array
from project4.ros.ground_detection_node import PLANE_LAYOUT
from project4.sim.depth_camera import DepthCameraConfig

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
WAIT = 90.0   # [s wall] hang guard per message


class GroundCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('ground_check')
        cls.pairs, cls.lock = {}, threading.Lock()

        def keep(kind):
            def on(msg):
                with cls.lock:
                    cls.pairs.setdefault(msg.header.stamp.to_nsec(), {})[kind] = msg
            return on
        rospy.Subscriber('/ground_detection/mask', Image, keep('mask'), queue_size=20, buff_size=2 ** 22)
        rospy.Subscriber('/ground_truth/camera/labels', Image, keep('labels'), queue_size=20, buff_size=2 ** 22)
        drive = rospy.Publisher(DRIVE_TOPIC, AckermannDriveStamped, queue_size=1)
        rospy.wait_for_message('/camera/depth/image_raw', Image, timeout=WAIT)
        cmd = AckermannDriveStamped()
        cmd.drive.speed = 1.0
        rate = rospy.Rate(20)
        start = rospy.get_time()
        while rospy.get_time() - start < 3.0 and not rospy.is_shutdown():   # 3 m along the top straight
            cmd.header.stamp = rospy.Time.now()
            drive.publish(cmd)
            rate.sleep()
        drive.publish(AckermannDriveStamped())

    def test_images_and_camera_info(self):
        cam = DepthCameraConfig()
        depth = rospy.wait_for_message('/camera/depth/image_raw', Image, timeout=WAIT)
        color = rospy.wait_for_message('/camera/color/image_raw', Image, timeout=WAIT)
        info = rospy.wait_for_message('/camera/color/camera_info', CameraInfo, timeout=WAIT)
        self.assertEqual((depth.encoding, depth.width, depth.height), ('32FC1', cam.width, cam.height))
        self.assertEqual((color.encoding, color.width, color.height), ('rgb8', cam.width, cam.height))
        self.assertEqual((info.width, info.height), (cam.width, cam.height))
        self.assertEqual(depth.header.frame_id, info.header.frame_id)
        d = image_to_array(depth)
        self.assertGreater(np.isfinite(d).mean(), 0.5)
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        t = buffer.lookup_transform('base_link', depth.header.frame_id, rospy.Time(0), rospy.Duration(10.0))
        self.assertAlmostEqual(t.transform.translation.z, cam.camera_z, places=3)

    def test_mask_agrees_with_the_labels(self):
        rospy.wait_for_message('/ground_detection/mask', Image, timeout=WAIT)
        rospy.sleep(1.0)
        with self.lock:
            both = [p for p in self.pairs.values() if len(p) == 2]
        self.assertGreater(len(both), 5)
        tp = fp = fn = 0
        for p in both:
            mask = image_to_array(p['mask']) == 255
            floor = image_to_array(p['labels']) == 1
            tp += np.count_nonzero(mask & floor)
            fp += np.count_nonzero(mask & ~floor)
            fn += np.count_nonzero(~mask & floor)
        self.assertGreater(tp / (tp + fp), 0.98)      # precision (issue target 0.99 on whole laps)
        self.assertGreater(tp / (tp + fn), 0.97)      # recall (0.98)

    def test_floor_plane_matches_the_mount(self):
        cam = DepthCameraConfig()
        msg = rospy.wait_for_message('/ground_detection/plane', Float32MultiArray, timeout=WAIT)
        plane = dict(zip(PLANE_LAYOUT, msg.data))
        self.assertEqual(plane['fitted'], 1.0)
        self.assertAlmostEqual(plane['height'], cam.camera_z, delta=0.01)
        self.assertAlmostEqual(plane['pitch'], cam.camera_pitch, delta=np.radians(0.5))

    def test_obstacle_scan_and_ground_map(self):
        scan = rospy.wait_for_message('/ground_detection/scan', LaserScan, timeout=WAIT)
        self.assertEqual(scan.header.frame_id, 'base_link')
        occ = rospy.wait_for_message('/map', OccupancyGrid, timeout=WAIT)
        deadline = rospy.get_time() + 30.0
        while True:
            ground = rospy.wait_for_message('/ground_map', OccupancyGrid, timeout=WAIT)
            free = np.count_nonzero(np.asarray(ground.data) == 0)
            if free > 200 or rospy.get_time() > deadline:
                break
        self.assertEqual((ground.info.width, ground.info.height), (occ.info.width, occ.info.height))
        self.assertAlmostEqual(ground.info.resolution, occ.info.resolution, places=6)
        self.assertGreater(free, 200)     # the floor seen along 3 m of the straight


if __name__ == '__main__':
    rostest.rosrun('project4', 'ground_check', GroundCheck, sys.argv)
