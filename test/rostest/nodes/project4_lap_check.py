#!/usr/bin/env python3
"""rostest node: slam_main plans (waypoints, path published), drives a full lap and finishes, no collision."""
import json
import time
import unittest

import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from nav_msgs.msg import Path
from std_msgs.msg import String, UInt32
from visualization_msgs.msg import MarkerArray


class LapCheck(unittest.TestCase):
    def test_lap(self):
        got = {'states': [], 'result': None, 'collisions': 0, 'path': None, 'waypoints': None, 'cmds': 0}
        rospy.Subscriber('/slam_main/state', String, lambda m: got['states'].append(m.data))
        rospy.Subscriber('/slam_main/result', String, lambda m: got.__setitem__('result', json.loads(m.data)))
        rospy.Subscriber('/simulator/collisions', UInt32, lambda m: got.__setitem__('collisions', m.data))
        rospy.Subscriber('/planned_path', Path, lambda m: got.__setitem__('path', m))
        rospy.Subscriber('/waypoints', MarkerArray, lambda m: got.__setitem__('waypoints', m))
        rospy.Subscriber('/vesc/high_level/ackermann_cmd_mux/input/nav_0', AckermannDriveStamped,
                         lambda m: got.__setitem__('cmds', got['cmds'] + 1))
        end = time.time() + rospy.get_param('~timeout', 200.0)
        while time.time() < end and got['result'] is None and not rospy.is_shutdown():
            time.sleep(0.2)
        result = got['result']
        self.assertIsNotNone(result, f'slam_main did not finish; states seen {got["states"]}')
        self.assertEqual(result['error'], '')
        self.assertEqual(result['laps_completed'], 1)
        self.assertEqual(got['collisions'], 0)
        self.assertIn('RUNNING', got['states'])
        self.assertEqual(got['states'][-1], 'FINISH')
        self.assertIsNotNone(got['path'])
        self.assertGreater(len(got['path'].poses), 100)
        self.assertIsNotNone(got['waypoints'])
        self.assertGreater(got['cmds'], 100)


if __name__ == '__main__':
    rospy.init_node('project4_lap_check')
    rostest.rosrun('project4', 'project4_lap_check', LapCheck)
