#!/usr/bin/env python3
"""Simulator core speed (no ROS): one scripted lap of the course track with every sensor on.

Prints simulated seconds per wall second (target >= 20) and the time per 1081-beam scan, and writes
benchmarks/results/bench_simulator.json (project4.evaluation.results).
Usage: bench_simulator.py [--map maps/mymap.yaml] [--speed 2.0] [--physics-rate 200] [--repeat 3] [--result PATH]
"""
import argparse
import math
import os
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result
from project4.maps import load_map
from project4.sim.config import SimulatorConfig
from project4.sim.lidar import scan_angles
from project4.sim.simulator import LidarReading, Simulator

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Clockwise loop through the corridor centres of the course track (clear of its boxes), back to the start.
COURSE_LOOP = np.array([(-3.5, 12.0), (3.5, 12.0), (3.5, -11.3), (-3.5, -11.3), (-3.5, 12.0)])


class LapDriver:
    """Pure pursuit along a closed path (M, 2), with a progress index so the start/finish is unambiguous."""

    def __init__(self, path, lookahead, wheelbase):
        self.path, self.lookahead, self.wheelbase = path, lookahead, wheelbase
        self.index = 0

    def steering(self, pose):
        """Steering angle [rad] towards the path point `lookahead` [m] ahead of the nearest one."""
        x, y, yaw = pose
        window = self.path[self.index:self.index + 50]
        self.index += int(np.argmin(np.hypot(window[:, 0] - x, window[:, 1] - y)))
        d = np.hypot(self.path[self.index:, 0] - x, self.path[self.index:, 1] - y)
        ahead = np.flatnonzero(d > self.lookahead)
        tx, ty = self.path[self.index + int(ahead[0])] if len(ahead) else self.path[-1]
        alpha = math.atan2(ty - y, tx - x) - yaw
        return math.atan2(2.0 * self.wheelbase * math.sin(alpha), self.lookahead)

    @property
    def finished(self):
        return self.index >= len(self.path) - 3


def densify(points, step=0.1):
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        n = max(int(np.hypot(*(b - a)) / step), 1)
        out += [a + (b - a) * k / n for k in range(1, n + 1)]
    return np.array(out)


def run_lap(occupancy_map, config, speed, control_rate):
    """One scripted lap; returns its measurements (wall and CPU seconds, simulated seconds, scans, ...)."""
    t0 = time.perf_counter()
    sim = Simulator(config, occupancy_map, np.random.default_rng(0))
    build = time.perf_counter() - t0
    path = densify(COURSE_LOOP)
    lap_length = float(np.sum(np.hypot(*np.diff(COURSE_LOOP, axis=0).T)))
    scan_time = [0.0]
    scan_fn = sim.lidar.scan

    def timed_scan(pose, rng):
        t = time.perf_counter()
        out = scan_fn(pose, rng)
        scan_time[0] += time.perf_counter() - t
        return out

    sim.lidar.scan = timed_scan
    period = 1.0 / control_rate
    driver = LapDriver(path, 1.2, config.wheelbase)
    scans = 0
    travelled = 0.0
    last = sim.pose
    t0, c0 = time.perf_counter(), time.process_time()
    while not driver.finished and sim.time < 4.0 * lap_length / speed:
        sim.command(speed, driver.steering(sim.pose))
        scans += sum(isinstance(e, LidarReading) for e in sim.advance(period))
        travelled += float(np.hypot(*(sim.pose[:2] - last[:2])))
        last = sim.pose
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    # the ray caster alone, at poses along the lap (no noise)
    angles = scan_angles(config.num_beams, config.angle_min, config.angle_max)
    t = time.perf_counter()
    for x, y in path[::5]:
        sim.caster.cast_rays((x, y), angles, config.range_max)
    cast = (time.perf_counter() - t) / len(path[::5])
    return dict(sim=sim, build=build, lap_length=lap_length, travelled=travelled, scans=scans, wall=wall,
                cpu=cpu, scan=scan_time[0] / max(scans, 1), cast=cast,
                step=(wall - scan_time[0]) / sim.step_count)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_map = os.path.join(ROOT, 'maps', 'mymap.yaml')
    if not os.path.exists(default_map):
        default_map = os.path.join(ROOT, '..', 'shared', 'data', 'course', 'mymap.yaml')
    parser.add_argument('--map', default=default_map)
    parser.add_argument('--speed', type=float, default=2.0, help='[m/s]')
    parser.add_argument('--physics-rate', type=float, default=200.0, help='[Hz]')
    parser.add_argument('--control-rate', type=float, default=20.0, help='[Hz] scripted driver')
    parser.add_argument('--repeat', type=int, default=3, help='laps; the fastest is reported (shared machine)')
    parser.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_simulator.json)')
    args, _ = parser.parse_known_args(argv)

    occupancy_map = load_map(args.map)
    config = SimulatorConfig(physics_rate=args.physics_rate)
    runs = [run_lap(occupancy_map, config, args.speed, args.control_rate) for _ in range(max(args.repeat, 1))]
    best = min(runs, key=lambda r: r['wall'])
    sim = best['sim']
    laps = ', '.join(f'{sim.time / r["wall"]:.1f}' for r in runs)
    print(f'map {os.path.relpath(args.map)}: {len(sim.walls.rects)} wall rectangles, '
          f'{sim.caster.num_segments} boundary segments (built in {best["build"] * 1e3:.1f} ms)')
    print(f'lap: {best["travelled"]:.1f} m of {best["lap_length"]:.1f} m at {args.speed} m/s, {sim.collisions} '
          f'collisions, {sim.time:.2f} s simulated, physics {args.physics_rate:g} Hz, lidar {config.num_beams} '
          f'beams at {config.scan_rate:g} Hz ({best["scans"]} scans), encoders {config.encoder_rate:g} Hz, '
          f'imu {config.imu_rate:g} Hz; fastest of {len(runs)} laps')
    print(f'speed: {sim.time / best["wall"]:.1f} simulated s per wall s ({best["wall"] / sim.time * 1e3:.1f} ms '
          f'wall per simulated s, target <= 50); {sim.time / best["cpu"]:.1f} simulated s per CPU s; '
          f'all laps: {laps}')
    print(f'per scan (ray cast + noise, inside the run): {best["scan"] * 1e3:.3f} ms; ray cast alone: '
          f'{min(r["cast"] for r in runs) * 1e3:.3f} ms')
    print(f'per physics step (all but the scans): {best["step"] * 1e6:.1f} us')
    c = 'Simulator'
    what = f'{config.num_beams}-beam lidar at {config.scan_rate:g} Hz, physics {args.physics_rate:g} Hz, all sensors'
    rows = [metric(c, f'simulated s per wall s, course lap, {what} (fastest of {len(runs)})', sim.time / best['wall'],
                   'x real time', target='>= 20'),
            metric(c, 'simulated s per CPU s, same lap', sim.time / best['cpu'], 'x real time'),
            metric(c, f'one {config.num_beams}-beam scan with noise (inside the run)', 1e3 * best['scan'], 'ms'),
            metric(c, 'one physics step (all but the scans)', 1e6 * best['step'], 'us')]
    print('result', write_result('bench_simulator', rows, command_line(), args.result))


if __name__ == '__main__':
    main()
