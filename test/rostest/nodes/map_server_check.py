#!/usr/bin/env python3
"""rostest node: map_server's /map, /map_metadata and static_map carry exactly the map file."""
import unittest

import numpy as np
import rospy
import rostest
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap

from project4.maps import load_map
from project4.ros.conversions import msg_to_occupancy_map


class MapServerCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('map_server_check')
        cls.expected = load_map(rospy.get_param('~map'))
        cls.alt_expected = load_map(rospy.get_param('~alt_map'))

    def assert_same_map(self, msg, expected=None, frame_id='map'):
        expected = self.expected if expected is None else expected
        self.assertEqual(msg.header.frame_id, frame_id)
        self.assertEqual((msg.info.width, msg.info.height), (expected.width, expected.height))
        self.assertAlmostEqual(msg.info.resolution, expected.resolution, places=6)
        got = msg_to_occupancy_map(msg)
        np.testing.assert_allclose(got.origin, expected.origin, atol=1e-6)
        np.testing.assert_array_equal(got.data, expected.data)

    def test_map_from_yaml_filename_param_and_frame_id(self):
        msg = rospy.wait_for_message('/alt/map', OccupancyGrid, timeout=30.0)
        self.assert_same_map(msg, self.alt_expected, frame_id='world')
        rospy.wait_for_service('/alt/static_map', timeout=30.0)
        self.assert_same_map(rospy.ServiceProxy('/alt/static_map', GetMap)().map, self.alt_expected, 'world')

    def test_latched_map(self):
        msg = rospy.wait_for_message('/map', OccupancyGrid, timeout=30.0)
        self.assert_same_map(msg)
        # the course map: 179 x 540, origin (-4.5, -13.5); the start cell is free, the island occupied
        self.assertEqual((msg.info.width, msg.info.height), (179, 540))
        data = np.asarray(msg.data, dtype=np.int8).reshape(540, 179)
        self.assertEqual(data[int((12.0 + 13.5) / 0.05), int((-3.5 + 4.5) / 0.05)], 0)
        self.assertEqual(data[270, 90], 100)

    def test_map_metadata(self):
        info = rospy.wait_for_message('/map_metadata', MapMetaData, timeout=30.0)
        self.assertEqual((info.width, info.height), (self.expected.width, self.expected.height))
        self.assertAlmostEqual(info.resolution, self.expected.resolution, places=6)
        self.assertAlmostEqual(info.origin.position.x, self.expected.origin[0], places=6)
        self.assertAlmostEqual(info.origin.position.y, self.expected.origin[1], places=6)

    def test_static_map_service(self):
        rospy.wait_for_service('static_map', timeout=30.0)
        response = rospy.ServiceProxy('static_map', GetMap)()
        self.assert_same_map(response.map)


if __name__ == '__main__':
    rostest.rosrun('project4', 'map_server_check', MapServerCheck)
