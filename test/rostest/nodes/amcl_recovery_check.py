#!/usr/bin/env python3
"""rostest node: amcl global localization and kidnapped-robot recovery (issue #3) with the real nodes.

Drives the course's centre line at SPEED by pure pursuit on /ground_truth/odom (a test driver: ground truth
steers the car, localization is what is measured), then
1. calls global_localization after WARMUP_TIME; /amcl_pose must be within POS_TOL / YAW_TOL of ground
   truth after at most GLOBAL_MAX_DISTANCE of travel (issue: 5 m, + ROS-timing margin) and stay there for
   the rest of the GLOBAL_DRIVE phase;
2. teleports the car KIDNAP_JUMP along the track (/simulator/teleport); /amcl_pose must be back within
   POS_TOL within KIDNAP_MAX_TIME of sim time (issue: 5 s, + margin) and stay there for the rest of the
   KIDNAP_DRIVE phase.
Every amcl pose is compared with ground truth interpolated at the pose's stamp (never across the teleport).
~results_file (optional): the figures as JSON (tools/eval_amcl_recovery runs this scenario for many seeds).
"""
import json
import threading
import time
import unittest

import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread, project4/ros/__init__.py)
import numpy as np
import rospy
import rostest
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Pose2D, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from std_srvs.srv import Empty

from project4.control.pure_pursuit import PurePursuit, PurePursuitConfig
from project4.geometry import wrap_angle
from project4.maps.course_track import centerline
from project4.ros.conversions import pose_to_array

DRIVE_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
SPEED = 2.0                 # [m/s] commanded speed
LOOKAHEAD = 1.0             # [m] pure-pursuit look-ahead distance
WHEELBASE = 0.325           # [m] (config/simulator.yaml)
MAX_STEER = 0.34            # [rad]
SPACING = 0.1               # [m] between centre-line points
WARMUP_TIME = 2.0           # [s sim] of driving (tracking from the start pose) before global_localization
#                             (~warmup_time)
GLOBAL_DRIVE = 12.0         # [m] of travel after the global_localization call, then the kidnap (~global_drive)
GLOBAL_MAX_DISTANCE = 6.0   # [m] travel by which amcl must have converged (issue: 5 m)
KIDNAP_JUMP = 5.0           # [m] along the centre line
KIDNAP_DRIVE = 11.0         # [s sim] of driving after the teleport
KIDNAP_MAX_TIME = 6.0       # [s sim] by which amcl must be back (issue: 5 s)
POS_TOL = 0.25              # [m]
YAW_TOL = 0.1               # [rad]
JUMP = 1.0                  # [m] between consecutive ground-truth samples: the teleport
MAX_GAP = 0.1               # [s] largest ground-truth gap interpolated over
WALL_BUDGET = 330.0         # [s wall] a hang guard for the whole scenario (startup included; ~60 s idle)


class AmclRecoveryCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('amcl_recovery_check')
        cls.lock = threading.Lock()
        cls.truth, cls.poses = [], []
        cls.line = centerline(SPACING)
        cls.pursuit = PurePursuit(cls.line, PurePursuitConfig(wheelbase=WHEELBASE, ld_min=LOOKAHEAD, ld_gain=0.0,
                                                              ld_max=LOOKAHEAD, max_steering=MAX_STEER))
        cls.steered = None      # the last pose steered from (a jump beyond JUMP resets the pursuit)
        cls.events, cls.failure = {}, None
        cls.results = {}
        rospy.Subscriber('/ground_truth/odom', Odometry, cls.on_truth, queue_size=100)
        rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, cls.on_pose, queue_size=100)
        cls.drive = rospy.Publisher(DRIVE_TOPIC, AckermannDriveStamped, queue_size=1)
        cls.teleport = rospy.Publisher('/simulator/teleport', Pose2D, queue_size=1, latch=True)
        cls.wall_end = time.monotonic() + WALL_BUDGET
        try:
            cls.run_scenario()
        finally:
            cls.drive.publish(AckermannDriveStamped())

    @classmethod
    def on_truth(cls, msg):
        with cls.lock:
            cls.truth.append((msg.header.stamp.to_sec(), *pose_to_array(msg.pose.pose)))

    @classmethod
    def on_pose(cls, msg):
        with cls.lock:
            cls.poses.append((msg.header.stamp.to_sec(), *pose_to_array(msg.pose.pose)))

    @classmethod
    def latest_truth(cls):
        with cls.lock:
            return np.array(cls.truth[-1]) if cls.truth else None

    @classmethod
    def travelled(cls):
        """(N,) times, (N,) cumulative distance [m] of ground truth, teleport jumps left out."""
        with cls.lock:
            tr = np.array(cls.truth)
        step = np.hypot(np.diff(tr[:, 1]), np.diff(tr[:, 2]))
        step[step > JUMP] = 0.0
        return tr[:, 0], np.concatenate([[0.0], np.cumsum(step)])

    @classmethod
    def steer(cls, pose):
        """Pure pursuit on the centre line from map pose (x, y, yaw): steering angle [rad]."""
        if cls.steered is not None and np.hypot(*(pose[:2] - cls.steered[:2])) > JUMP:
            cls.pursuit.reset(pose)
        cls.steered = pose
        return cls.pursuit.command(pose, SPEED).steering

    @classmethod
    def drive_until(cls, done):
        """Publish pure-pursuit commands at 20 Hz until done() or the wall budget runs out; False then."""
        rate = rospy.Rate(20)
        while not rospy.is_shutdown() and time.monotonic() < cls.wall_end:
            if done():
                return True
            cmd = AckermannDriveStamped()
            cmd.drive.speed, cmd.drive.steering_angle = SPEED, cls.steer(cls.latest_truth()[1:])
            cls.drive.publish(cmd)
            rate.sleep()
        return False

    @classmethod
    def run_scenario(cls):
        while not (cls.truth and cls.poses) and time.monotonic() < cls.wall_end - 40.0:
            if rospy.is_shutdown():
                return
            time.sleep(0.1)
        if not (cls.truth and cls.poses):
            cls.failure = 'no /ground_truth/odom or /amcl_pose during startup'
            return
        t0 = rospy.get_time()
        if not cls.drive_until(lambda: rospy.get_time() - t0 >= rospy.get_param('~warmup_time', WARMUP_TIME)):
            cls.failure = 'wall budget ran out during warm-up'
            return
        # 1. global localization while driving
        rospy.wait_for_service('/global_localization', timeout=10.0)
        rospy.ServiceProxy('/global_localization', Empty)()
        # every pose stamped after this comes from the re-spread filter (our /clock may lag the simulator's)
        with cls.lock:
            cls.events['global'] = max(rospy.get_time(), cls.truth[-1][0], cls.poses[-1][0])
            cls.results['global_at'] = [float(v) for v in cls.truth[-1][1:]]
        s_call = cls.travelled()[1][-1]
        global_drive = rospy.get_param('~global_drive', GLOBAL_DRIVE)
        if not cls.drive_until(lambda: cls.travelled()[1][-1] - s_call >= global_drive):
            cls.failure = 'wall budget ran out during the global localization drive'
            return
        # 2. kidnap: 5 m further along the centre line, heading along it
        pose = cls.latest_truth()
        k = int(np.argmin(np.hypot(cls.line[:, 0] - pose[1], cls.line[:, 1] - pose[2])))
        n = len(cls.line)
        a, b = cls.line[(k + int(KIDNAP_JUMP / SPACING)) % n], cls.line[(k + int(KIDNAP_JUMP / SPACING) + 1) % n]
        cls.events['kidnap_target'] = (float(a[0]), float(a[1]), float(np.arctan2(b[1] - a[1], b[0] - a[0])))
        cls.events['kidnap_from'] = tuple(float(v) for v in pose[1:])
        cls.events['kidnap_cmd'] = rospy.get_time()
        cls.teleport.publish(Pose2D(*cls.events['kidnap_target']))
        cls.drive_until(lambda: cls.jump_time() is not None or rospy.get_time() - cls.events['kidnap_cmd'] > 2.0)
        t_jump = cls.jump_time()
        if t_jump is None:
            cls.failure = 'the simulator did not teleport the car within 2 s'
            return
        cls.events['kidnap'] = t_jump
        if not cls.drive_until(lambda: rospy.get_time() - t_jump >= KIDNAP_DRIVE):
            cls.failure = 'wall budget ran out during the kidnap drive'
            return
        rospy.sleep(0.5)   # the last poses in flight
        cls.events['end'] = rospy.get_time()

    @classmethod
    def jump_time(cls):
        """Stamp of the first ground-truth sample after the teleport command that jumped > JUMP, or None."""
        with cls.lock:
            tr = np.array(cls.truth)
        step = np.hypot(np.diff(tr[:, 1]), np.diff(tr[:, 2]))
        idx = np.nonzero((step > JUMP) & (tr[1:, 0] >= cls.events['kidnap_cmd'] - 0.1))[0]
        return float(tr[idx[0] + 1, 0]) if len(idx) else None

    @classmethod
    def errors(cls, t_from, t_to):
        """(M, 4) [stamp, position error (m), yaw error (rad), travelled distance (m)] for amcl poses
        stamped in [t_from, t_to), ground truth interpolated at each stamp (not across a jump)."""
        with cls.lock:
            tr, poses = np.array(cls.truth), np.array(cls.poses)
        times, s_cum = cls.travelled()
        out = []
        for t, x, y, yaw in poses[(poses[:, 0] >= t_from) & (poses[:, 0] < t_to)]:
            k = int(np.searchsorted(tr[:, 0], t))
            if k == 0 or k >= len(tr):
                continue
            a, b = tr[k - 1], tr[k]
            if b[0] - a[0] > MAX_GAP or np.hypot(b[1] - a[1], b[2] - a[2]) > JUMP:
                continue
            f = (t - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 0.0
            q = a[1:] + f * np.array([b[1] - a[1], b[2] - a[2], wrap_angle(b[3] - a[3])])
            out.append((t, np.hypot(x - q[0], y - q[1]), abs(wrap_angle(yaw - q[2])), np.interp(t, times, s_cum)))
        return np.array(out).reshape(-1, 4)

    @classmethod
    def record(cls, **figures):
        """Add figures to ~results_file (JSON), if that parameter is set."""
        cls.results.update(figures)
        path = rospy.get_param('~results_file', '')
        if path:
            with open(path, 'w', encoding='utf-8') as f:
                json.dump(cls.results, f, indent=1)

    @staticmethod
    def print_series(name, e, t0):
        """One line of (sim time since t0 [s], travelled [m], position error [m], yaw error [deg]) per pose."""
        s0 = e[0, 3] if len(e) else 0.0
        rows = ' '.join(f'({t - t0:.2f},{s - s0:.1f},{p:.2f},{np.degrees(a):.1f})' for t, p, a, s in e)
        print(f'amcl_recovery {name} series (t s, travelled m, error m, error deg): {rows}', flush=True)

    def test_1_global_localization(self):
        self.assertIn('global', self.events, self.failure)
        t_call = self.events['global']
        e = self.errors(t_call, self.events.get('kidnap_cmd', np.inf))
        self.print_series('global', e, t_call)
        with self.lock:
            stamps = np.array([p[0] for p in self.poses])
        warm = stamps[stamps < t_call]
        print(f'amcl_recovery: amcl_pose rate {len(warm) / max(np.ptp(warm), 1e-9):.1f} Hz (sim) while tracking, '
              f'{len(e) / max(np.ptp(e[:, 0]), 1e-9) if len(e) > 1 else 0:.1f} Hz after global_localization',
              flush=True)
        self.assertGreaterEqual(len(e), 10, f'too few amcl poses after global_localization ({len(e)})')
        times, s_cum = self.travelled()
        s_call = np.interp(t_call, times, s_cum)
        good = (e[:, 1] < POS_TOL) & (e[:, 2] < YAW_TOL)
        bad = np.nonzero(~good)[0]
        first = 0 if len(bad) == 0 else int(bad[-1]) + 1
        if good.any():
            print(f'amcl_recovery global: first within {POS_TOL} m / {YAW_TOL} rad after '
                  f'{e[np.argmax(good), 3] - s_call:.2f} m', flush=True)
        self.record(global_first_within_m=float(e[np.argmax(good), 3] - s_call) if good.any() else None,
                    global_converged_m=float(e[first, 3] - s_call) if first < len(e) else None,
                    global_travel_m=float(e[-1, 3] - s_call))
        self.assertLess(first, len(e), f'not converged at the end of the drive: last errors '
                                       f'{np.round(e[-5:, 1], 3).tolist()} m, {np.round(e[-5:, 2], 3).tolist()} rad')
        dist, delay = e[first, 3] - s_call, e[first, 0] - t_call
        after = e[first:]
        print(f'amcl_recovery global: {len(e)} poses over {e[-1, 3] - s_call:.1f} m; converged (and stayed) after '
              f'{dist:.2f} m / {delay:.2f} s sim; then max error {after[:, 1].max():.3f} m, '
              f'{np.degrees(after[:, 2].max()):.2f} deg over {e[-1, 3] - e[first, 3]:.1f} m', flush=True)
        self.assertLessEqual(dist, GLOBAL_MAX_DISTANCE, f'converged only after {dist:.2f} m of travel')
        self.assertGreaterEqual(e[-1, 3] - e[first, 3], 4.0, 'too little travel after convergence to check it stays')

    def test_2_kidnap_recovery(self):
        self.assertIn('end', self.events, self.failure)
        t_jump = self.events['kidnap']
        e = self.errors(t_jump, self.events['end'])
        self.print_series('kidnap', e, t_jump)
        self.assertGreaterEqual(len(e), 10, f'too few amcl poses after the kidnap ({len(e)})')
        good = e[:, 1] < POS_TOL
        bad = np.nonzero(~good)[0]
        first = 0 if len(bad) == 0 else int(bad[-1]) + 1
        if good.any():
            print(f'amcl_recovery kidnap: first within {POS_TOL} m after {e[np.argmax(good), 0] - t_jump:.2f} s',
                  flush=True)
        self.record(kidnap_from=self.events['kidnap_from'], kidnap_to=self.events['kidnap_target'],
                    kidnap_first_within_s=float(e[np.argmax(good), 0] - t_jump) if good.any() else None,
                    kidnap_recovered_s=float(e[first, 0] - t_jump) if first < len(e) else None)
        self.assertLess(first, len(e), f'not recovered by the end: last errors {np.round(e[-5:, 1], 3).tolist()} m')
        delay = e[first, 0] - t_jump
        after = e[first:]
        print(f'amcl_recovery kidnap: {self.events["kidnap_from"]} -> {self.events["kidnap_target"]}; {len(e)} '
              f'poses; error right after the jump {e[0, 1]:.2f} m; back within {POS_TOL} m (and stayed) after '
              f'{delay:.2f} s sim; then max error {after[:, 1].max():.3f} m, {np.degrees(after[:, 2].max()):.2f} deg '
              f'over {e[-1, 0] - e[first, 0]:.1f} s', flush=True)
        self.assertLessEqual(delay, KIDNAP_MAX_TIME, f'amcl back only after {delay:.2f} s')
        self.assertGreaterEqual(e[-1, 0] - e[first, 0], 3.0, 'too little time after recovery to check it stays')


if __name__ == '__main__':
    rostest.rosrun('project4', 'amcl_recovery_check', AmclRecoveryCheck)
