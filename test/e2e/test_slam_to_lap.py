"""End to end (issue #5 section 3): map the course track with launch/slam.launch (simulator on the true map,
scan matcher odometry, slam, follow-the-gap explorer, one lap), save the map, then drive one lap with the
whole stack (tools/evaluate: AMCL and slam_main on the SLAM map, the simulator's walls from the true map).

Slow (~3-4 min of wall time on 2 cores): runs only with PROJECT4_E2E=1 (`make e2e`), each stage on a ROS
master of its own (a free port), as tools/in_workspace does. Run it inside tools/in_workspace.
Figures (map agreement, lap result) are printed; PROJECT4_E2E_KEEP=DIR keeps the map and report there.
"""
import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from project4.mapping.map_agreement import wall_agreement
from project4.maps import load_map

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WORLD = os.path.join(ROOT, 'maps', 'mymap.yaml')
MAPPING_RTF = 1.0        # real_time_factor of the mapping run (the SLAM node drops scans beyond what it keeps up with)
MAPPING_SPEED = 1.5      # [m/s] explorer top speed
MAPPING_TIMEOUT = 150.0  # [s] wall time for the mapping lap
EVAL_RTF = 1.0
EVAL_TIMEOUT = 150.0     # [s] wall time for the driving lap

pytestmark = pytest.mark.skipif(os.environ.get('PROJECT4_E2E') != '1',
                                reason='slow end-to-end run: set PROJECT4_E2E=1 (make e2e)')


def free_port():
    s = socket.socket()
    s.bind(('127.0.0.1', 0))
    port = s.getsockname()[1]
    s.close()
    return port


def stop(proc, timeout=30.0):
    """SIGINT the process group (roslaunch shuts its nodes down, slam saves its map), SIGKILL if it hangs."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def build_map(workdir):
    """Run slam.launch for one lap; returns (saved YAML path, log text, wall time [s], lap finished)."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{port}', ROS_IP='127.0.0.1')
    base = os.path.join(workdir, 'slam_map')
    log_path = os.path.join(workdir, 'slam.log')
    cmd = ['roslaunch', '-p', str(port), 'project4', 'slam.launch', f'map:={WORLD}', 'laps:=1',
           f'speed:={MAPPING_SPEED}', f'real_time_factor:={MAPPING_RTF}', f'save_as:={base}', 'random_seed:=1']
    t0 = time.time()
    with open(log_path, 'w') as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            proc.wait(timeout=MAPPING_TIMEOUT)
        except subprocess.TimeoutExpired:
            pass
        finally:
            stop(proc)
    with open(log_path) as f:
        text = f.read()
    return base + '.yaml', text, time.time() - t0, 'explorer: lap 1 done' in text


def drive_lap(workdir, slam_yaml):
    """tools/evaluate one lap on the SLAM map over the true world; returns (report dict, wall time [s])."""
    report = os.path.join(workdir, 'lap.json')
    cmd = [sys.executable, os.path.join(ROOT, 'tools', 'evaluate'), '--map', slam_yaml, '--world', WORLD,
           '--laps', '1', '--report', report, '--seed', '1', '--real-time-factor', str(EVAL_RTF),
           '--timeout', str(EVAL_TIMEOUT), '--no-png']
    t0 = time.time()
    subprocess.run(cmd, check=True, timeout=EVAL_TIMEOUT + 60.0, cwd=ROOT)
    with open(report) as f:
        return json.load(f), time.time() - t0


def test_slam_map_then_lap(tmp_path):
    workdir = os.environ.get('PROJECT4_E2E_KEEP') or str(tmp_path)
    os.makedirs(workdir, exist_ok=True)
    t0 = time.time()
    slam_yaml, log, map_wall, lap_done = build_map(workdir)
    assert lap_done, f'the explorer did not finish its lap within {MAPPING_TIMEOUT} s (see {workdir}/slam.log)'
    assert os.path.exists(slam_yaml), 'slam did not save the map on shutdown'
    slam_map, true_map = load_map(slam_yaml), load_map(WORLD)
    agree = wall_agreement(slam_map, true_map, tolerance=2)
    print(f'\nmapping: {map_wall:.1f} s wall; saved {slam_map.width} x {slam_map.height} map; '
          f'walls found {agree.found:.3f}, precise {agree.precise:.3f} (tolerance 2 cells)')
    assert agree.found > 0.7, f'the SLAM map misses walls: {agree}'
    assert agree.precise > 0.6, f'the SLAM map has walls where there are none: {agree}'
    report, lap_wall = drive_lap(workdir, slam_yaml)
    print(f'lap on the SLAM map: {lap_wall:.1f} s wall; ' + json.dumps(
        {k: report.get(k) for k in ('completed', 'laps_completed', 'lap_times_s', 'collisions', 'min_clearance_m',
                                    'loc_rmse_m', 'loc_max_err_m', 'error')}))
    print(f'total {time.time() - t0:.1f} s wall')
    assert report['collisions'] == 0
    assert report['laps_completed'] >= 1 and report['completed'], report.get('error')
