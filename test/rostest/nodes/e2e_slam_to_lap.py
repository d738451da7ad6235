#!/usr/bin/env python3
"""rostest node (issue #5 section 3): build the course track's map with launch/slam.launch, then lap it.

Stage 1: slam.launch (simulator on the true map, scan-matcher odometry, slam, follow-the-gap explorer) for one
lap at ~mapping_speed; the slam node saves the map when the explorer ends the run. Stage 2: tools/evaluate
drives one lap with the whole stack (map_server + AMCL + slam_main) on that saved SLAM map, the simulator's
walls from the true map. Each stage runs on a ROS master of its own (a free port) as a child process, since
map_server must start on a map file that does not exist before stage 1 ends. Asserts: the mapping lap ended,
the map was saved, its walls agree with the true map's within two cells (10 cm) both ways after the best small
rigid fit (map_agreement.aligned_wall_agreement: the map's shape, not where odometry anchored its frame)
by at least ~min_walls (slam_to_lap.test: 0.75, a bound on a broadly right map; measured 0.82-1.0 over 13
runs on 2026-12-13, 0.80 for a map of the old code that was squeezed 0.6 m along a corridor, whose lap
failed), and the lap on it finished without a collision: the issue's requirement. Figures are printed (rostest's log); ~keep_dir keeps the files.
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np
import rospy
import rostest

from project4.mapping.map_agreement import aligned_wall_agreement, wall_agreement
from project4.maps import load_map
from project4.ros.free_port import free_port

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
WORLD = os.path.join(ROOT, 'maps', 'mymap.yaml')


def stop(proc, timeout=30.0):
    """SIGINT the process group (roslaunch shuts its nodes down, slam saves its map), SIGKILL if it hangs."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def build_map(workdir, speed, timeout, seed, record=False):
    """slam.launch for one lap on a master of its own: (saved YAML path, log text, wall time [s], lap finished).

    record: also keep a bag (workdir/mapping.bag) of the scans, tf, odometry, ground truth and SLAM trajectory.
    """
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_IP='127.0.0.1')
    base = os.path.join(workdir, 'slam_map')
    log_path = os.path.join(workdir, 'slam.log')
    cmd = ['roslaunch', '-p', str(port), 'project4', 'slam.launch', f'map:={WORLD}', 'laps:=1', f'speed:={speed}',
           f'save_as:={base}', f'random_seed:={seed}']
    t0 = time.time()
    with open(log_path, 'w') as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        bag = None
        if record:
            time.sleep(1.0)
            bag = subprocess.Popen(['rosbag', 'record', '-O', os.path.join(workdir, 'mapping.bag'), '/scan', '/tf',
                                    '/tf_static', '/odom', '/ground_truth/odom', '/slam/trajectory', '__name:=e2e_bag'],
                                   stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass
        finally:
            stop(proc)
            if bag is not None:
                stop(bag)
    with open(log_path) as f:
        text = f.read()
    return base + '.yaml', text, time.time() - t0, 'explorer: lap 1 done' in text


def drive_lap(workdir, slam_yaml, timeout, seed):
    """tools/evaluate one lap on the SLAM map over the true world: (report dict, wall time [s])."""
    report = os.path.join(workdir, 'lap.json')
    cmd = [sys.executable, os.path.join(ROOT, 'tools', 'evaluate'), '--map', slam_yaml, '--world', WORLD,
           '--laps', '1', '--report', report, '--seed', str(seed), '--timeout', str(timeout), '--no-png']
    t0 = time.time()
    with open(os.path.join(workdir, 'evaluate.log'), 'w') as log:
        subprocess.run(cmd, check=True, timeout=timeout + 60.0, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                       env=dict(os.environ, ROS_IP='127.0.0.1'))
    with open(report) as f:
        return json.load(f), time.time() - t0


class SlamToLap(unittest.TestCase):
    def test_slam_map_then_lap(self):
        keep = rospy.get_param('~keep_dir', '')
        workdir = keep or tempfile.mkdtemp(prefix='project4-slam-to-lap-')
        os.makedirs(workdir, exist_ok=True)
        for name in ('slam_map.yaml', 'slam_map.pgm'):   # a map left by an earlier run must not count
            if os.path.exists(os.path.join(workdir, name)):
                os.remove(os.path.join(workdir, name))
        seed = int(rospy.get_param('~random_seed', 1))
        min_walls = float(rospy.get_param('~min_walls', 0.75))
        t0 = time.time()
        slam_yaml, log, map_wall, lap_done = build_map(workdir, float(rospy.get_param('~mapping_speed', 1.5)),
                                                       float(rospy.get_param('~mapping_timeout', 120.0)), seed,
                                                       bool(keep) and bool(rospy.get_param('~record', False)))
        self.assertTrue(lap_done, f'the explorer did not finish its lap (see {workdir}/slam.log)')
        self.assertTrue(os.path.exists(slam_yaml), f'slam did not save the map on shutdown ({workdir}/slam.log)')
        slam_map, true_map = load_map(slam_yaml), load_map(WORLD)
        agree = wall_agreement(slam_map, true_map, tolerance=2)
        shape, moved = aligned_wall_agreement(slam_map, true_map, tolerance=2)
        shape1, _ = aligned_wall_agreement(slam_map, true_map, tolerance=1)
        print(f'mapping: {map_wall:.1f} s wall; {slam_map.width} x {slam_map.height} map; walls found / precise '
              f'within two cells {agree.found:.3f} / {agree.precise:.3f}; after the best rigid fit (map moved by '
              f'{moved[0]:.2f} m, {moved[1]:.2f} m, {np.degrees(moved[2]):.2f} deg) {shape.found:.3f} / '
              f'{shape.precise:.3f}, within one cell {shape1.found:.3f} / {shape1.precise:.3f}', flush=True)
        self.assertGreaterEqual(shape.found, min_walls, f'the SLAM map misses true walls: {shape} ({workdir})')
        self.assertGreaterEqual(shape.precise, min_walls, f'the SLAM map has walls off the true ones: {shape}')
        report, lap_wall = drive_lap(workdir, slam_yaml, float(rospy.get_param('~lap_timeout', 120.0)), seed)
        print(f'lap on the SLAM map: {lap_wall:.1f} s wall; ' + json.dumps(
            {k: report.get(k) for k in ('completed', 'laps_completed', 'lap_times_s', 'collisions', 'min_clearance_m',
                                        'loc_rmse_m', 'loc_max_err_m', 'error')}), flush=True)
        print(f'total {time.time() - t0:.1f} s wall; files in {workdir}', flush=True)
        self.assertEqual(report['collisions'], 0, report)
        self.assertTrue(report['completed'] and report['laps_completed'] >= 1, report.get('error'))


if __name__ == '__main__':
    rospy.init_node('e2e_slam_to_lap')
    rostest.rosrun('project4', 'e2e_slam_to_lap', SlamToLap)
