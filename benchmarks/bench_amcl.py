#!/usr/bin/env python3
"""AMCL speed: filter updates per second for particles x beams, on one core, on the course map.

One "update" is what the node does per scan with update_min_d/a negative and resample_interval 1:
motion model (diff-corrected), likelihood_field weighting of the selected beams, KLD resampling and
the cluster estimate. KLD-sampling is pinned (min_particles = max_particles = N) so that N is the
particle count of every update. A second table times the laser model alone (particles x beams gather).
The particles sit in a cloud of 0.3 m / 0.1 rad around a pose in the corridor; scans are simulated.

Prints the tables and writes benchmarks/results/bench_amcl.json (project4.evaluation.results).

Usage: tools/in_workspace python benchmarks/bench_amcl.py [--quick] [--result PATH]
"""
import argparse
import os
import sys
import time

# BLAS on one thread, as in the nodes (project4/ros/__init__.py): an idle OpenBLAS worker spins between the
# filter's small matrix products and its CPU time would be counted as the filter's
os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, 'src'))

from project4.evaluation.results import command_line, metric, write_result  # noqa: E402
from project4.laser_scan import LaserScan  # noqa: E402
from project4.localization import AmclConfig, AmclFilter  # noqa: E402
from project4.localization.beams import select_beams  # noqa: E402
from project4.localization.raycast import GridRayCaster  # noqa: E402
from project4.maps import load_map  # noqa: E402

PARTICLES = (500, 1000, 2000, 5000, 10000, 20000)
BEAMS = (30, 60, 120, 240)
POSE = np.array([3.5, 2.0, -np.pi / 2])
LASER = np.array([0.265, 0.0, 0.0])


def _time(fn, min_time):
    """Calls per second of CPU time of this process (robust to other processes on a shared machine)."""
    fn()
    n, t0 = 0, time.process_time()
    while True:
        fn()
        n += 1
        dt = time.process_time() - t0
        if dt >= min_time and n >= 3:
            return n / dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--quick', action='store_true', help='shorter timing (CI smoke run)')
    ap.add_argument('--map', default=os.path.join(ROOT, 'maps', 'mymap.yaml'))
    ap.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_amcl.json)')
    args, _ = ap.parse_known_args(argv)
    min_time = 0.1 if args.quick else 0.5
    occ = load_map(args.map)
    caster = GridRayCaster(occ)
    angle_min, inc, n_scan = -2.356194, 4.712389 / 1080, 1081
    angles = angle_min + inc * np.arange(n_scan)
    lp = POSE[:2] + 0.265 * np.array([np.cos(POSE[2]), np.sin(POSE[2])])
    scan = caster.cast(lp[0], lp[1], POSE[2] + angles, 10.0)
    scan[scan >= 10.0] = np.inf
    laser_scan = LaserScan(scan, angle_min, inc, 0.1, 10.0)
    print(f'# bench_amcl: {args.map}, scan 1081 beams, likelihood_field, diff-corrected; updates per CPU second '
          f'(process time, one thread), load average {os.getloadavg()[0]:.1f}')
    full = {}
    model_only = {}
    for n in PARTICLES:
        for b in BEAMS:
            cfg = AmclConfig(min_particles=n, max_particles=n, kld_err=0.05, laser_max_beams=b,
                             laser_max_range=12.0, odom_model_type='diff-corrected', odom_alpha1=0.01,
                             odom_alpha2=0.02, odom_alpha3=0.01, odom_alpha4=0.02, laser_z_hit=0.5,
                             laser_z_rand=0.5, laser_likelihood_max_dist=1.0, update_min_d=-1, update_min_a=-1,
                             resample_interval=1, recovery_alpha_slow=0.0, recovery_alpha_fast=0.0,
                             initial_pose_x=POSE[0], initial_pose_y=POSE[1], initial_pose_a=POSE[2],
                             initial_cov_xx=0.09, initial_cov_yy=0.09, initial_cov_aa=0.01)
            amcl = AmclFilter(occ, cfg, rng=np.random.default_rng(0))
            odom = np.zeros(3)
            state = {'odom': odom}

            def step():
                state['odom'] = state['odom'] + np.array([0.02, 0.0, 0.001])
                amcl.update(state['odom'], laser_scan, LASER)
            full[n, b] = _time(step, min_time)
            beams = select_beams(laser_scan, b, -1.0, 12.0)
            parts = amcl.particles[:n] if amcl.n_particles >= n else np.resize(amcl.particles, (n, 3))
            model_only[n, b] = _time(lambda: amcl.laser_model.log_likelihood(parts, beams, LASER), min_time)
    for title, table in (('full filter update (motion + likelihood_field + KLD resampling + clusters)', full),
                         ('likelihood_field model alone', model_only)):
        print(f'\n{title}: updates/s')
        print('particles | ' + ' | '.join(f'{b:>4d} beams' for b in BEAMS))
        for n in PARTICLES:
            print(f'{n:9d} | ' + ' | '.join(f'{table[n, b]:10.0f}' for b in BEAMS))
    print(f'\ntarget: >= 100 updates/s at 2000 x 60: {full[2000, 60]:.0f} updates/s '
          f'({1000 / full[2000, 60]:.2f} ms); ROS amcl reference ~1.7 ms at ~500 x 60: ours '
          f'{1000 / full[500, 60]:.2f} ms')
    c = 'AMCL'
    rows = [metric(c, 'full filter update, 2000 particles x 60 beams (CPU time, one thread)', full[2000, 60],
                   'updates/s', target='>= 100'),
            metric(c, 'full filter update, 500 particles x 60 beams', 1000 / full[500, 60], 'ms',
                   anchor=('ROS amcl (C++), ~500 x 60, recorded course lap', 1.7)),
            metric(c, 'full filter update, 20000 particles x 60 beams', 1000 / full[20000, 60], 'ms'),
            metric(c, 'likelihood_field model alone, 2000 particles x 60 beams', 1000 / model_only[2000, 60], 'ms')]
    print('result', write_result('bench_amcl', rows, command_line(), args.result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
