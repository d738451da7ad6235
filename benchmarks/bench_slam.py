#!/usr/bin/env python3
"""bench_slam: particle-filter SLAM throughput on the simulated course lap (2 m/s, 40 Hz, 1081 beams).

Prints, per particle count: scans/s, CPU ms per filter update, the real-time factor (lap time / CPU time)
and the trajectory RMSE against ground truth; writes benchmarks/results/bench_slam.json (project4.evaluation.results).
Run: tools/in_workspace python benchmarks/bench_slam.py [--laps 0.5] [--result PATH]
"""
import argparse
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result
from project4.laser_scan import LaserScan
from project4.mapping.simulated_lap import simulate_lap
from project4.mapping.slam import ParticleSlam
from project4.mapping.slam_config import SlamConfig


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--laps', type=float, default=0.5)
    p.add_argument('--particles', type=int, nargs='+', default=[1, 10, 30, 60])
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_slam.json)')
    args, _ = p.parse_known_args(argv)
    rows = []
    lap = simulate_lap(np.random.default_rng(1), laps=args.laps)
    log = lap.log
    print(f'simulated course lap: {len(log)} scans of {log.beam_count} beams, {log.duration:.1f} s at 2 m/s')
    for n in args.particles:
        slam = ParticleSlam(SlamConfig(particles=n), log.laser_pose, np.random.default_rng(1), initial_pose=lap.truth[0])
        t0 = time.process_time()
        for k in range(len(log)):
            slam.process_scan(log.odom_poses[k], LaserScan.of_log(log, k))
        cpu = time.process_time() - t0
        stamps, poses = slam.trajectory()
        idx = np.searchsorted(log.times, stamps)
        rmse = np.sqrt(np.mean(np.sum((poses[:, :2] - lap.truth[idx, :2]) ** 2, axis=1)))
        print(f'particles {n:3d}: {len(log) / cpu:7.1f} scans/s, {1000 * cpu / slam.updates:6.1f} ms/update, '
              f'{log.duration / cpu:5.2f} x real time, RMSE {rmse:.3f} m')
        what = f'{n} particles, simulated course lap ({args.laps:g} lap, 1081 beams, 40 Hz)'
        rows += [metric('SLAM', f'{what}: real-time factor (CPU time)', log.duration / cpu, 'x real time',
                        target='>= 2' if n == 30 else None),
                 metric('SLAM', f'{n} particles: CPU time per filter update', 1000 * cpu / slam.updates, 'ms',
                        anchor=('slam_gmapping (C++), recorded course lap', '340-470')),
                 metric('SLAM', f'{n} particles: trajectory RMSE against ground truth', rmse, 'm')]
    print('result', write_result('bench_slam', rows, command_line(), args.result))


if __name__ == '__main__':
    main()
