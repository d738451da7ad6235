#!/usr/bin/env python3
"""Offline AMCL replay of the real logs (tools/replay_amcl's code): convergence, map consistency, speed.

Wean Hall robotdata1-4 (global localization, 20000 particles at the start) and the TurtleBot4 bag
(tracking from the first odometry pose). Prints per run: convergence time [s of log] and distance [m of
odometry], share of beams within 0.2 m of a wall, filter updates/s, wall time vs log time.

Writes benchmarks/results/bench_replay.json (project4.evaluation.results) unless the data is absent.
Usage: tools/in_workspace python benchmarks/bench_replay.py [--quick]   (--quick: robotdata1 + TurtleBot4)
"""
import argparse
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'src'))

from project4.datasets.cmu_wean import read_wean_log, read_wean_map  # noqa: E402
from project4.datasets.rosbag2_scans import read_rosbag2_laser_log  # noqa: E402
from project4.evaluation.replay import (TURTLEBOT4_INITIAL_STD, TURTLEBOT4_PARAMS, WEAN_PARAMS,  # noqa: E402
                                        make_config, replay_log, replay_metrics, summarize)
from project4.evaluation.results import command_line, write_result  # noqa: E402
from project4.maps import distance_to_obstacles, load_map  # noqa: E402

DATA = os.path.normpath(os.path.join(ROOT, '..', 'shared', 'data', 'logs'))


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument('--quick', action='store_true')
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_replay.json)')
    args, _ = parser.parse_known_args(argv)
    rows = []
    if not os.path.isdir(DATA):
        print(f'no data at {DATA}; skipped')
        return 0
    print(f'{"run":28s} {"conv s":>7s} {"conv m":>7s} {"share":>6s} {"upd/s":>6s} {"wall s":>7s} {"log s":>6s} {"x rt":>5s}')
    occ = read_wean_map(os.path.join(DATA, 'cmu_wean', 'wean.dat.gz'))
    dist = distance_to_obstacles(occ)
    config = make_config(WEAN_PARAMS)
    for n in ((1,) if args.quick else (1, 2, 3, 4)):
        log = read_wean_log(os.path.join(DATA, 'cmu_wean', f'robotdata{n}.log.gz'))
        r = replay_log(log, occ, config, np.random.default_rng(args.seed), initial='global')
        s = summarize(r, log, occ, dist, global_start=True)
        print(f'{"wean robotdata%d global" % n:28s} {s["convergence_time_s"]:7.1f} {s["convergence_distance_m"]:7.1f} '
              f'{s["near_wall_share"]:6.3f} {s["updates_per_s"]:6.1f} {s["wall_time_s"]:7.1f} {s["log_time_s"]:6.1f} '
              f'{s["realtime_factor"]:5.1f}', flush=True)
        rows += replay_metrics(s, f'CMU Wean robotdata{n}, global start, seed {args.seed}')
    bag = os.path.join(DATA, 'turtlebot4_mac', 'macfirst_floor_take_2')
    if not os.path.isdir(bag):
        print(f'no TurtleBot4 bag at {bag}; skipped')
        print('result', write_result('bench_replay', rows, command_line(), args.result))
        return 0
    log = read_rosbag2_laser_log(bag)
    occ = load_map(os.path.join(DATA, 'turtlebot4_mac', 'mac_1st_floor_final.yaml'))
    initial = (log.odom_poses[0], np.diag(np.square(TURTLEBOT4_INITIAL_STD)))
    r = replay_log(log, occ, make_config(TURTLEBOT4_PARAMS), np.random.default_rng(args.seed), initial=initial)
    s = summarize(r, log, occ, distance_to_obstacles(occ), global_start=False)
    print(f'{"turtlebot4 tracking":28s} {"-":>7s} {"-":>7s} {s["near_wall_share"]:6.3f} {s["updates_per_s"]:6.1f} '
          f'{s["wall_time_s"]:7.1f} {s["log_time_s"]:6.1f} {s["realtime_factor"]:5.1f}')
    rows += replay_metrics(s, f'TurtleBot4 bag, tracking from a rough start, seed {args.seed}')
    print('result', write_result('bench_replay', rows, command_line(), args.result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
