#!/usr/bin/env python3
"""rostest node: amcl killed (SIGKILL) mid-lap is respawned by the launch file and resumes from its saved pose;
slam_main brakes while no pose comes, drives on, and the lap completes without a collision (amcl_respawn.test)."""
import json
import os
import signal
import threading
import time
import unittest
import xmlrpc.client

import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread)
import numpy as np
import rosgraph
import rosnode
import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from std_msgs.msg import String, UInt32

from project4.control.mission import MainConfig
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
KILL_AFTER = 12.0       # [m] driven from the start before amcl is killed (on the first straight's far half)
FIRST_POSE_TOL = 0.3    # [m] the respawned amcl's first pose against ground truth
STOP_SLACK = 0.15       # [s] after pose_timeout (+ this), the commands are stops until a pose comes
BRAKE_MARGIN = 0.5      # [m] beyond speed * (pose_timeout + STOP_SLACK) + speed^2 / (2 a_decel)
HANG_GUARD = 240.0      # [s wall] the whole scenario (about 60 s idle)


def amcl_pid(caller):
    """The process id of /amcl (its XML-RPC getPid), or None while it is not registered or not answering."""
    try:
        uri = rosnode.get_api_uri(rosgraph.Master(caller), '/amcl', skip_cache=True)
        if not uri:
            return None
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid(caller)
        return int(pid) if code == 1 else None
    except (OSError, rosnode.ROSNodeIOException, xmlrpc.client.Error):
        return None


class AmclRespawn(unittest.TestCase):
    def test_amcl_killed_mid_lap(self):
        rospy.init_node('amcl_respawn_check')
        caller = rospy.get_name()
        lock = threading.Lock()
        truth, poses, commands = [], [], []
        got = {'result': None, 'collisions': 0}

        def on_truth(m):
            with lock:
                truth.append((m.header.stamp.to_sec(), *pose_to_array(m.pose.pose)))

        def on_pose(m):
            with lock:
                poses.append((rospy.get_time(), m.header.stamp.to_sec(), *pose_to_array(m.pose.pose)))

        def on_cmd(m):
            with lock:
                commands.append((rospy.get_time(), m.drive.speed))

        rospy.Subscriber('/ground_truth/odom', Odometry, on_truth, queue_size=200)
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, on_pose, queue_size=200)
        rospy.Subscriber(DRIVE_TOPIC, AckermannDriveStamped, on_cmd, queue_size=200)
        rospy.Subscriber('/slam_main/result', String, lambda m: got.__setitem__('result', json.loads(m.data)))
        rospy.Subscriber('/simulator/collisions', UInt32, lambda m: got.__setitem__('collisions', m.data))
        end = time.monotonic() + HANG_GUARD

        def driven():
            with lock:
                if len(truth) < 2:
                    return 0.0
                xy = np.array(truth)[:, 1:3]
            return float(np.hypot(*np.diff(xy, axis=0).T).sum())

        while driven() < KILL_AFTER and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.05)
        self.assertGreaterEqual(driven(), KILL_AFTER, 'the car never drove')
        saved = rospy.get_param('/amcl/saved_pose', None)
        self.assertIsInstance(saved, dict, 'amcl saved no pose')
        pid = amcl_pid(caller)
        self.assertIsNotNone(pid, 'no pid for /amcl')
        with lock:
            speed = float(np.hypot(*(np.array(truth[-1][1:3]) - truth[-11][1:3]))
                          / max(truth[-1][0] - truth[-11][0], 1e-3))
        os.kill(pid, signal.SIGKILL)
        t_kill = rospy.get_time()
        wall_kill = time.monotonic()

        # the respawned amcl: a new process, and its first pose (the first that arrived after the kill and
        # was stamped after it: the latched pose of the dead one is not it)
        new_pid = None
        while time.monotonic() < end and not rospy.is_shutdown():
            with lock:
                fresh = [p for p in poses if p[0] > t_kill and p[1] > t_kill]
            if fresh:
                break
            if new_pid is None:
                p = amcl_pid(caller)
                new_pid = p if p not in (None, pid) else None
            time.sleep(0.05)
        self.assertTrue(fresh, 'no amcl_pose after the kill: not respawned')
        down_wall = time.monotonic() - wall_kill
        t_back, stamp = fresh[0][0], fresh[0][1]
        if new_pid is None:
            new_pid = amcl_pid(caller)
        self.assertNotEqual(new_pid, pid, 'amcl was not restarted')

        while got['result'] is None and time.monotonic() < end and not rospy.is_shutdown():
            time.sleep(0.2)
        with lock:
            tr, cmds = np.array(truth), np.array(commands)
        k = int(np.argmin(np.abs(tr[:, 0] - stamp)))
        self.assertLess(abs(tr[k, 0] - stamp), 0.05, 'no ground truth near the first pose')
        err = float(np.hypot(*(np.array(fresh[0][2:4]) - tr[k, 1:3])))
        self.assertLess(err, FIRST_POSE_TOL, f'the respawned amcl started {err:.2f} m off')

        cfg = MainConfig()
        # stops from pose_timeout (+ slack) after the kill until the pose came back
        window = (cmds[:, 0] > t_kill + cfg.pose_timeout + STOP_SLACK) & (cmds[:, 0] < t_back)
        self.assertTrue(np.all(cmds[window, 1] == 0.0), 'slam_main drove on without a pose')
        at_kill = tr[int(np.argmin(np.abs(tr[:, 0] - t_kill))), 1:3]
        at_back = tr[int(np.argmin(np.abs(tr[:, 0] - t_back))), 1:3]
        travel = float(np.hypot(*(at_back - at_kill)))
        brake = speed * (cfg.pose_timeout + STOP_SLACK) + speed ** 2 / (2.0 * cfg.a_decel) + BRAKE_MARGIN
        self.assertLess(travel, brake, f'{travel:.2f} m driven while amcl was down (limit {brake:.2f} m)')
        moving_after = cmds[(cmds[:, 0] > t_back) & (cmds[:, 1] > 0.0)]
        self.assertGreater(len(moving_after), 0, 'slam_main never drove on')

        result = got['result']
        print(f'amcl killed at {speed:.2f} m/s after {KILL_AFTER:.0f} m, pid {pid} -> {new_pid}; first pose after '
              f'{t_back - t_kill:.2f} s ROS time ({down_wall:.2f} s wall), {err:.3f} m off; {travel:.2f} m driven '
              f'meanwhile (braking limit {brake:.2f} m); {int(window.sum())} stop commands; result '
              f'{json.dumps(result)}; collisions {got["collisions"]}', flush=True)
        self.assertIsNotNone(result, 'slam_main did not finish')
        self.assertEqual(result['error'], '')
        self.assertEqual(result['laps_completed'], 1)
        self.assertGreaterEqual(result['pose_stops'], 1)
        self.assertEqual(got['collisions'], 0)


if __name__ == '__main__':
    rostest.rosrun('project4', 'amcl_respawn_check', AmclRespawn)
