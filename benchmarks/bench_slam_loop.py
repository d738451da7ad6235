#!/usr/bin/env python3
"""bench_slam_loop: cost of the loop-closure back end (pose graph optimization) on synthetic graphs.

A trajectory of K nodes around a 50 m square (0.5 m steps, odometry drifting 0.02 deg per step) with an exact loop
edge every lap from the last node of each lap to the first: prints, per K, the CPU time of one
optimization (10 Levenberg-Marquardt iterations at most) and the position error before / after.
Writes benchmarks/results/bench_slam_loop.json (project4.evaluation.results).
Run: tools/in_workspace python benchmarks/bench_slam_loop.py [--nodes 1000 5000] [--result PATH]
"""
import argparse
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result
from project4.geometry import compose, relative
from project4.mapping.pose_graph import PoseGraph


def square_laps(k, side=50.0, step=0.5):
    per_side = int(side / step)
    poses = [np.zeros(3)]
    while len(poses) < k:
        turn = np.pi / 2 if len(poses) % per_side == 0 else 0.0
        poses.append(compose(poses[-1], np.array([step, 0.0, turn])))
    return np.array(poses), 4 * per_side


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--nodes', type=int, nargs='+', default=[1000, 5000])
    p.add_argument('--huber', type=float, default=float('inf'), help='Huber threshold on loop edges [sigmas]')
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_slam_loop.json)')
    args, _ = p.parse_known_args(argv)
    rows = []
    rng = np.random.default_rng(1)
    for k in args.nodes:
        truth, lap = square_laps(k)
        rel = relative(truth[:-1], truth[1:])
        noisy = rel + np.column_stack([rng.normal(0, 0.01, k - 1), rng.normal(0, 0.01, k - 1),
                                       np.radians(0.02) + rng.normal(0, 0.002, k - 1)])
        g = PoseGraph(huber=args.huber)
        pose = truth[0]
        g.add_node(pose)
        info = np.diag([1e4, 1e4, 1e5])
        for n, d in enumerate(noisy):
            pose = compose(pose, d)
            g.add_node(pose)
            g.add_edge(n, n + 1, d, info)
        for start in range(0, k - lap, lap):
            g.add_edge(start, start + lap, relative(truth[start], truth[start + lap]), info, robust=True)
        before = np.hypot(*(g.poses[:, :2] - truth[:, :2]).T).max()
        t0 = time.process_time()
        result = g.optimize(iterations=10)
        cpu = time.process_time() - t0
        after = np.hypot(*(g.poses[:, :2] - truth[:, :2]).T).max()
        print(f'{k} nodes, {g.edge_count} edges ({len(g.loop_edges())} loops): optimize {1000 * cpu:.0f} ms CPU, '
              f'{result.iterations} iterations; max position error {before:.2f} m -> {after:.2f} m')
        rows += [metric('SLAM', f'pose graph of {k} nodes (square laps): one optimization', 1000 * cpu, 'ms'),
                 metric('SLAM', f'pose graph of {k} nodes: max position error after it', after, 'm',
                        note=f'{before:.2f} m before')]
    print('result', write_result('bench_slam_loop', rows, command_line(), args.result))


if __name__ == '__main__':
    main()
