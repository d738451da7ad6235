#!/usr/bin/env python3
"""rostest node: two whole stacks (launch/project4.launch in <group ns="car1"> and <group ns="car2">, one /clock)
each localize and lap the course track, and nothing of a stack leaks out of its namespace or frame prefix.

Checked per car: slam_main's result (one lap, no error), no collision, amcl_pose in the car's own map frame and
within a margin of that car's /carN/ground_truth/odom (read for evaluation only). Checked for the graph: every
topic a stack's node publishes or subscribes and every service it offers lies under /car1/ or /car2/ (or is one
of ROS 1's global topics: /clock, /tf, /tf_static, /rosout; car1's simulator also reads /car2/odom), /car1/scan
and /car2/scan exist and /scan does not, and every tf frame on /tf and /tf_static carries a car's prefix. Both
cars' ground truth is stamped on the one clock.
"""
import json
import threading
import time
import unittest

import numpy as np
import rosgraph
import rospy
import rostest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String, UInt32
from tf2_msgs.msg import TFMessage

from project4.geometry import wrap_angle
from project4.ros.conversions import pose_to_array

CARS = ('car1', 'car2')
GLOBAL_TOPICS = {'/clock', '/tf', '/tf_static', '/rosout'}   # one per master in ROS 1
# the one crossing on purpose: the clock's simulator waits for the other stack's odometry (sync_topic)
CROSSINGS = {('/car1/simulator', 'subscribes', '/car2/odom')}
MAX_STAMP_GAP = 0.05   # [s] between an amcl_pose and the ground truth it is compared with


class Car:
    """What the check reads of one stack."""

    def __init__(self, name):
        self.name, self.lock = name, threading.Lock()
        self.result, self.states, self.collisions = None, [], 0
        self.truth, self.errors, self.pose_frames = [], [], set()
        ns = f'/{name}'
        rospy.Subscriber(f'{ns}/slam_main/result', String, self.on_result)
        rospy.Subscriber(f'{ns}/slam_main/state', String, lambda m: self.states.append(m.data))
        rospy.Subscriber(f'{ns}/simulator/collisions', UInt32, lambda m: setattr(self, 'collisions', m.data))
        rospy.Subscriber(f'{ns}/ground_truth/odom', Odometry, self.on_truth, queue_size=50)
        rospy.Subscriber(f'{ns}/amcl_pose', PoseWithCovarianceStamped, self.on_pose, queue_size=10)

    def on_result(self, msg):
        self.result = json.loads(msg.data)

    def on_truth(self, msg):
        with self.lock:
            self.truth.append((msg.header.stamp.to_sec(), pose_to_array(msg.pose.pose)))
            del self.truth[:-400]

    def on_pose(self, msg):
        t, p = msg.header.stamp.to_sec(), pose_to_array(msg.pose.pose)
        with self.lock:
            self.pose_frames.add(msg.header.frame_id)
            if not self.truth:
                return
            times = np.array([s for s, _ in self.truth])
            k = int(np.argmin(np.abs(times - t)))
            if abs(times[k] - t) <= MAX_STAMP_GAP:
                q = self.truth[k][1]
                self.errors.append((float(np.hypot(*(p[:2] - q[:2]))), float(abs(wrap_angle(p[2] - q[2])))))

    def newest_truth_stamp(self):
        with self.lock:
            return self.truth[-1][0] if self.truth else None


class TwoStacksCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.frames = set()
        rospy.Subscriber('/tf', TFMessage, cls.on_tf, queue_size=100)
        rospy.Subscriber('/tf_static', TFMessage, cls.on_tf, queue_size=10)
        cls.cars = {name: Car(name) for name in CARS}
        end = time.time() + rospy.get_param('~timeout', 240.0)
        while (time.time() < end and not rospy.is_shutdown()
               and any(car.result is None for car in cls.cars.values())):
            time.sleep(0.2)
        cls.stamps = {name: car.newest_truth_stamp() for name, car in cls.cars.items()}
        cls.state = rosgraph.Master(rospy.get_name()).getSystemState()

    @classmethod
    def on_tf(cls, msg):
        for t in msg.transforms:
            cls.frames.update((t.header.frame_id.lstrip('/'), t.child_frame_id.lstrip('/')))

    def test_1_both_cars_lap(self):
        for name, car in self.cars.items():
            with self.subTest(car=name):
                self.assertIsNotNone(car.result, f'{name}: slam_main did not finish; states {car.states}')
                self.assertEqual(car.result['error'], '')
                self.assertEqual(car.result['laps_completed'], 1)
                self.assertEqual(car.collisions, 0)
                print(f'two_stacks: {name} lap times {car.result["lap_times_s"]} s', flush=True)

    def test_2_both_cars_localize(self):
        for name, car in self.cars.items():
            with self.subTest(car=name):
                with car.lock:
                    errors = np.array(car.errors)
                    frames = set(car.pose_frames)
                self.assertEqual(frames, {f'{name}/map'})
                self.assertGreaterEqual(len(errors), 100, f'{name}: too few amcl_pose messages matched')
                rmse = float(np.sqrt(np.mean(errors[:, 0] ** 2)))
                print(f'two_stacks: {name} {len(errors)} poses, position RMSE {rmse:.3f} m, max '
                      f'{errors[:, 0].max():.3f} m, max yaw error {np.degrees(errors[:, 1].max()):.2f} deg', flush=True)
                # a lap's localization RMSE is ~0.03-0.05 m (docs/BENCHMARKS.md): wide margins
                self.assertLess(rmse, 0.2)
                self.assertLess(errors[:, 0].max(), 0.6)
                self.assertLess(errors[:, 1].max(), 0.2)

    def test_3_one_clock(self):
        # both simulators stamp on the one /clock: the follower keeps within the lockstep lead of it
        s1, s2 = (self.stamps[name] for name in CARS)
        self.assertIsNotNone(s1)
        self.assertIsNotNone(s2)
        self.assertLess(abs(s1 - s2), 0.5, f'ground truth stamps {s1:.3f} s and {s2:.3f} s')

    def test_4_names_stay_in_their_namespace(self):
        publishers, subscribers, services = self.state
        topics = {t for t, _ in publishers}
        for name in CARS:
            self.assertIn(f'/{name}/scan', topics)
            self.assertIn(f'/{name}/amcl_pose', topics)
        for course_name in ('/scan', '/odom', '/map', '/amcl_pose', '/vesc/high_level/ackermann_cmd_mux/input/nav_0'):
            self.assertNotIn(course_name, topics)
        stack_nodes = set()
        for kind, entries in (('publishes', publishers), ('subscribes', subscribers), ('serves', services)):
            for topic, nodes in entries:
                for node in nodes:
                    car = node.split('/')[1]
                    if car not in CARS:
                        continue
                    stack_nodes.add(node)
                    self.assertTrue(topic.startswith(f'/{car}/') or (kind != 'serves' and topic in GLOBAL_TOPICS)
                                    or (node, kind, topic) in CROSSINGS, f'{node} {kind} {topic}')
        for name in CARS:
            for node in ('simulator', 'map_server', 'laser_scan_matcher', 'amcl', 'slam_main'):
                self.assertIn(f'/{name}/{node}', stack_nodes)
        others = {n for _, nodes in publishers for n in nodes} - stack_nodes - {rospy.get_name(), '/rosout'}
        self.assertFalse(others, f'nodes outside the two stacks: {sorted(others)}')

    def test_5_frames_carry_their_prefix(self):
        frames = set(self.frames)
        self.assertTrue({'car1/odom', 'car1/base_link', 'car1/laser', 'car1/map', 'car2/odom', 'car2/base_link',
                         'car2/laser', 'car2/map'} <= frames, sorted(frames))
        self.assertFalse({f for f in frames if f.split('/')[0] not in CARS}, sorted(frames))


if __name__ == '__main__':
    rospy.init_node('two_stacks_check')
    rostest.rosrun('project4', 'two_stacks_check', TwoStacksCheck)
