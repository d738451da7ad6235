#!/usr/bin/env python3
"""Laser scan matcher (PL-ICP keyframe odometry, no ROS): speed and accuracy on simulated course laps.

Speed: per-scan time of KeyframeOdometry.process on 1081-beam scans, one core (pinned, BLAS threads 1),
as wall time and as CPU time of this process (the latter is less affected by a loaded machine); target
>= 100 scans/s. Accuracy: one lap of the course centre line at 2.5 m/s, 40 Hz scans with 0.01 m noise,
for scan only (constant-velocity prediction), with IMU, with IMU + wheel odometry: translation drift
(% of distance; target <= 1), heading drift (deg per 10 m; target <= 1), max position error (m;
target <= 1 for scan only). Configuration: config/laser_scan_matcher.yaml. Writes
benchmarks/results/bench_scan_matcher.json (project4.evaluation.results).
Usage: bench_scan_matcher.py [--laps 1] [--seed 1] [--speed 2.5] [--result PATH]
"""
import argparse
import os
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

from project4.evaluation.results import command_line, metric, write_result  # noqa: E402
from project4.scan_matching.evaluation import (BASE_TO_LASER, course_lap, course_walls, format_result,  # noqa: E402
                                               lap_metrics, load_yaml_config, run_odometry, simulate_sensors)
from project4.scan_matching.keyframe_odometry import KeyframeOdometry  # noqa: E402


def time_scans(trajectory, sensors, config, repeats=3):
    """Best-of-`repeats` per-scan (wall, cpu) times [s] arrays over the whole sequence, scan-only mode."""
    best = None
    for _ in range(repeats):
        odo = KeyframeOdometry(config, BASE_TO_LASER)
        wall, cpu = [], []
        for scan in sensors.scans:
            w0, c0 = time.perf_counter(), time.process_time()
            odo.process(scan)
            wall.append(time.perf_counter() - w0)
            cpu.append(time.process_time() - c0)
        wall, cpu = np.array(wall[1:]), np.array(cpu[1:])
        if best is None or wall.sum() < best[0].sum():
            best = (wall, cpu)
    return best


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--laps', type=float, default=1.0)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--speed', type=float, default=2.5, help='[m/s]')
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_scan_matcher.json)')
    args, _ = p.parse_known_args(argv)
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    config = load_yaml_config()
    trajectory = course_lap(args.speed, 40.0, args.laps)
    sensors = simulate_sensors(trajectory, course_walls(), np.random.default_rng(args.seed))
    n_beams = len(sensors.scans[0].ranges)
    print(f'scan matcher: {len(trajectory.times)} scans of {n_beams} beams, {args.speed} m/s, 40 Hz, '
          f'seed {args.seed}, one core')
    wall, cpu = time_scans(trajectory, sensors, config)
    print(f'speed: {1.0 / wall.mean():6.1f} scans/s wall (median {1e3 * np.median(wall):.2f} ms, '
          f'p95 {1e3 * np.percentile(wall, 95):.2f} ms), {1.0 / max(cpu.mean(), 1e-9):6.1f} scans/s CPU '
          f'(target >= 100)')
    c = 'Scan matcher'
    rows = [metric(c, f'PL-ICP keyframe odometry, {n_beams} beams, one core (CPU time)', 1.0 / max(cpu.mean(), 1e-9),
                   'scans/s', target='>= 100'),
            metric(c, f'PL-ICP keyframe odometry, {n_beams} beams, CPU time per scan', 1e3 * cpu.mean(), 'ms',
                   anchor=('ROS laser_scan_matcher (CSM 0.4.0)', 4))]
    inputs = f'{args.laps:g} lap at {args.speed:g} m/s, seed {args.seed}'
    for name, use_imu, use_odom in (('scan only (const. vel)', False, False), ('with IMU', True, False),
                                    ('with IMU + odom', True, True)):
        r = run_odometry(trajectory, sensors, config, use_imu, use_odom)
        print(format_result(name, r), flush=True)
        rows += lap_metrics(name, r, inputs, scan_only=not use_imu)
    print('result', write_result('bench_scan_matcher', rows, command_line(), args.result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
