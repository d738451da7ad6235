#!/usr/bin/env python3
"""bench_slam_wide: cost of the wide loop-closure search (branch and bound over max-pooled grids) by window size.

A 26 x 17 m room with boxes and wall stubs (exact ray cast, 360 beams, 1 cm noise, 180 points matched), a submap of
two scans; the guess is off by 70 % of the window in x and y and 6 deg. Prints, per translation half-window (yaw
+-10 deg, 0.1 m cells), the CPU time of one search (best pose + the alias test's runner-up), the blocks scored
against the poses in the window, and the error of the pose found.
Writes benchmarks/results/bench_slam_wide.json (project4.evaluation.results).
Run: tools/in_workspace python benchmarks/bench_slam_wide.py [--windows 2.5 5 10 15] [--result PATH]
"""
import argparse
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result
from project4.geometry import compose, ray_segment_ranges
from project4.mapping.wide_search import wide_search

ANGLES = np.linspace(-np.pi, np.pi, 360, endpoint=False)


def box(x0, y0, x1, y1):
    return np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]], dtype=float)


ROOM = np.vstack([box(-12, -8, 14, 9), box(-2, 1, -1, 2.5), box(3, -3, 4.5, -2), box(-8, 4, -6, 7),
                  [[1.0, 9.0, 1.0, 5.0], [-12.0, -1.0, -7.0, -1.0], [8.0, -8.0, 10.0, -4.0]]])


def cast(pose, rng, noise=0.01):
    r = ray_segment_ranges(pose[:2], ANGLES + pose[2], ROOM) + rng.normal(0.0, noise, ANGLES.size)
    return np.stack([r * np.cos(ANGLES), r * np.sin(ANGLES)], axis=1)[np.isfinite(r)]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--windows', type=float, nargs='+', default=[2.5, 5.0, 10.0, 15.0])
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_slam_wide.json)')
    args, _ = p.parse_known_args(argv)
    rows = []
    rng = np.random.default_rng(1)
    truth = np.array([0.5, -0.5, 0.3])
    hits = np.concatenate([compose(q, np.column_stack([s, np.zeros(len(s))]))[:, :2]
                           for q in (truth + [-1.0, 0.2, 0.1], truth + [0.8, -0.3, -0.2]) for s in [cast(q, rng)]])
    scan = cast(truth, rng)[::2]
    reach = np.hypot(scan[:, 0], scan[:, 1]).max()
    for window in args.windows:
        guess = compose(truth, np.array([0.7 * window, -0.7 * window, np.radians(6.0)]))
        t0 = time.process_time()
        m = wide_search(hits, guess, scan, window, np.radians(10.0), resolution=0.1)
        cpu = time.process_time() - t0
        poses = (2 * np.ceil(window / 0.1) + 1) ** 2 * (2 * np.ceil(np.radians(10.0) / (0.1 / reach)) + 1)
        err = np.hypot(*(m.pose[:2] - truth[:2]))
        print(f'window +-{window:4.1f} m, +-10 deg: {1000 * cpu:6.0f} ms CPU, {m.nodes} blocks scored for '
              f'{poses:.2e} poses ({100 * m.nodes / poses:.3f} %), error {err:.3f} m '
              f'{np.degrees(abs(m.pose[2] - truth[2])):.2f} deg, score {m.score:.2f}, runner-up {m.runner_up:.2f}')
        rows += [metric('SLAM', f'wide loop search, window +-{window:g} m / +-10 deg: CPU time', 1000 * cpu, 'ms'),
                 metric('SLAM', f'wide loop search, window +-{window:g} m: position error', err, 'm')]
    print('result', write_result('bench_slam_wide', rows, command_line(), args.result))


if __name__ == '__main__':
    main()
