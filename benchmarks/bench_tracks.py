#!/usr/bin/env python3
"""Lap many hard tracks offline: planning and control on the simulator's true pose (no localization).

The set: the course track (maps/mymap.yaml), the two maps/random_track_*.yaml, and --tracks generated tracks
(seeds 1..N, track_generator.HARD_TRACK: 1.2-2.0 m corridors, a hairpin, a chicane, bumps leaving 0.85 m).
Each is planned by LapMission (slam_main's logic, MainConfig defaults) and driven --laps laps on the Box2D
Simulator at 60 Hz of its clock as test/control/test_mission.py's drive() does. Per track: completion,
collisions (sim.collisions), lap times, the minimum-time references of the centre line and of the planned line
(tools/min_lap_time: lap_time at the simulated car's limits, speed_profile.CAR_LIMITS), the least clearance
of the car body's outline, whether the plan needed the car's own steering limit, and the CPU time. Writes JSON (default out/bench/bench_tracks.json) and
prints a table.

    tools/in_workspace python benchmarks/bench_tracks.py [--tracks 40] [--seeds 3,7] [--laps 1] [--band]
"""
import argparse
import dataclasses
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def track_set(seeds):
    """(name, OccupancyMap, start (3,)) of every track of the set: the course, the two random tracks and the
    hard tracks of `seeds`."""
    from project4.maps import load_map
    from project4.maps.track_generator import HARD_TRACK, generate_track
    from project4.maps.track_io import read_start_pose
    yield 'course', load_map(os.path.join(ROOT, 'maps', 'mymap.yaml')), np.array([-3.5, 12.0, 0.0])
    for name in ('random_track_3', 'random_track_6_narrow'):
        path = os.path.join(ROOT, 'maps', name + '.yaml')
        yield name, load_map(path), read_start_pose(path)
    for seed in seeds:
        track = generate_track(np.random.default_rng(seed), HARD_TRACK)
        yield f'hard {seed}', track.occupancy_map, np.asarray(track.start_pose, float)


def body_clearance(grid, poses, sim_cfg):
    """Least distance [m] from the car body's outline (rear-axle poses (P, 3)) to any obstacle or unknown cell
    (the distance transform at the outline's cells)."""
    from project4.maps import distance_to_obstacles
    dist = distance_to_obstacles(grid, unknown_is_obstacle=True)
    rear = -sim_cfg.body_rear_overhang
    front = rear + sim_cfg.body_length
    half = sim_cfg.body_width / 2
    f = np.linspace(0, 1, 6, endpoint=False)
    corners = np.array([[rear, -half], [front, -half], [front, half], [rear, half]])
    outline = np.vstack([a + f[:, None] * (b - a) for a, b in zip(corners, np.roll(corners, -1, 0))])
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    x = poses[:, 0:1] + c * outline[None, :, 0] - s * outline[None, :, 1]
    y = poses[:, 1:2] + s * outline[None, :, 0] + c * outline[None, :, 1]
    i, j = grid.world_to_cell(x.ravel(), y.ravel())
    inside = (i >= 0) & (i < dist.shape[1]) & (j >= 0) & (j < dist.shape[0])
    d = np.zeros(i.shape)
    d[inside] = dist[j[inside], i[inside]]
    return float(d.min())


def run_one(name, grid, start, args):
    from project4.control.mission import LapMission, MainConfig, State
    from project4.control.speed_profile import CAR_LIMITS, lap_time
    from project4.planning.map_rotation import RotatedMap
    from project4.planning.waypoints import WaypointError, centre_line
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    cpu0 = time.process_time()
    rot = RotatedMap.from_occupancy(grid)
    row = {'track': name, 'start': [round(float(v), 3) for v in start]}
    try:
        ref, ref_len = lap_time(centre_line(rot, start), CAR_LIMITS)
        row.update(min_lap_time_s=round(ref, 3), centre_line_m=round(ref_len, 3))
    except WaypointError as e:
        row.update(min_lap_time_s=None, centre_line_m=None, reference_error=str(e))
    config = MainConfig(start_x=float(start[0]), start_y=float(start[1]), start_yaw=float(start[2]), laps=args.laps,
                        racing_line=not args.band)
    mission = LapMission(config, np.random.default_rng(args.seed))
    planned = mission.plan(rot)
    row['planning_cpu_s'] = round(time.process_time() - cpu0, 2)
    if not planned:
        row.update(completed=False, laps_completed=0, collisions=None, lap_times_s=[], error=mission.error,
                   cpu_s=row['planning_cpu_s'])
        return row
    c = mission.circuit
    line_ref, _ = lap_time(c.path, CAR_LIMITS)
    row.update(fallback=c.fallback, line=c.line, path_max_kappa=round(float(np.abs(c.kappa).max()), 3),
               line_min_lap_time_s=round(line_ref, 3),
               kappa_limit=round(c.kappa_limit, 3), path_min_clearance_m=round(float(c.clearance.min()), 3))
    sim_cfg = dataclasses.replace(SimulatorConfig(), initial_pose_x=config.start_x, initial_pose_y=config.start_y,
                                  initial_pose_a=config.start_yaw, num_beams=9)
    sim = Simulator(sim_cfg, grid, np.random.default_rng(args.seed))
    poses = []
    max_time = 30.0 + 3.0 * args.laps * mission.pursuit.length / 1.0   # a lap at >= 0.33 m/s mean
    for k in range(int(max_time * config.rate)):
        # the mission's clock is the simulator's: ticks at `rate` on average, on whole physics steps
        cmd = mission.tick(sim.time, sim.pose)
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        sim.advance((k + 1) / config.rate - sim.time)
        poses.append(sim.pose)
        if mission.state == State.FINISH:
            break
    res = mission.result()
    laps = res['lap_times_s']
    done = mission.state == State.FINISH and len(laps) == args.laps
    row.update(completed=bool(done and sim.collisions == 0), laps_completed=len(laps), collisions=int(sim.collisions),
               lap_times_s=laps, replans=res['replans'],
               min_body_clearance_m=round(body_clearance(grid, np.array(poses), sim_cfg), 3),
               lap_over_reference=(round(min(laps) / row['min_lap_time_s'], 3)
                                   if laps and row.get('min_lap_time_s') else None),
               lap_over_line_reference=round(max(laps) / line_ref, 3) if laps else None,
               error=res['error'] or ('' if done else 'did not finish in time'), cpu_s=round(time.process_time() - cpu0, 2))
    return row


def machine():
    cpu = ''
    try:
        with open('/proc/cpuinfo') as f:
            cpu = next((line.split(':', 1)[1].strip() for line in f if line.startswith('model name')), '')
    except OSError:
        pass
    try:
        commit = subprocess.run(['git', '-C', ROOT, 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(['git', '-C', ROOT, 'status', '--porcelain', '--untracked-files=no'],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit, dirty = '', ''
    return {'commit': commit + ('+dirty' if dirty else ''), 'date': datetime.datetime.now().isoformat(timespec='seconds'),
            'cpu_model': cpu or platform.processor(), 'load_average': [round(v, 2) for v in os.getloadavg()]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--tracks', type=int, default=40, help='generated hard tracks, seeds 1..N')
    ap.add_argument('--seeds', default=None, help='the hard tracks of these seeds instead, e.g. 3,7,12')
    ap.add_argument('--laps', type=int, default=1)
    ap.add_argument('--seed', type=int, default=0, help='seed of the RRT and the simulator')
    ap.add_argument('--band', action='store_true', help="MainConfig.racing_line off: the elastic band's line")
    ap.add_argument('--json', default=os.path.join(ROOT, 'out', 'bench', 'bench_tracks.json'))
    ap.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_tracks.json)')
    args = ap.parse_args(argv)
    info = {'command': ' '.join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:]), **machine()}
    rows = []
    print(f"{'track':22s} {'result':10s} {'laps':>4s} {'coll':>4s} {'lap s':>7s} {'ref s':>7s} {'ratio':>6s} "
          f"{'line s':>7s} {'x line':>6s} {'clear m':>7s} {'line':18s} {'cpu s':>6s}  error", flush=True)
    seeds = ([int(v) for v in args.seeds.split(',')] if args.seeds else range(1, args.tracks + 1))
    for name, grid, start in track_set(seeds):
        row = run_one(name, grid, start, args)
        rows.append(row)
        lap = row['lap_times_s'][0] if row['lap_times_s'] else None
        line = (row.get('line', '-') + (' (car limit)' if row.get('fallback') else '')) if 'line' in row else '-'
        fmt = (lambda v, f: format(v, f) if v is not None else '-')
        print(f"{name:22s} {'clean' if row['completed'] else 'FAILED':10s} {row['laps_completed']:4d} "
              f"{fmt(row['collisions'], 'd'):>4s} {fmt(lap, '.2f'):>7s} {fmt(row.get('min_lap_time_s'), '.2f'):>7s} "
              f"{fmt(row.get('lap_over_reference'), '.3f'):>6s} {fmt(row.get('line_min_lap_time_s'), '.2f'):>7s} "
              f"{fmt(row.get('lap_over_line_reference'), '.3f'):>6s} {fmt(row.get('min_body_clearance_m'), '.3f'):>7s} "
              f"{line:18s} {row['cpu_s']:6.1f}  {row.get('error', '')[:160]}", flush=True)
    summary = {'tracks': len(rows), 'clean': sum(r['completed'] for r in rows),
               'not_planned': sum(r.get('line') is None for r in rows),
               'with_collisions': sum(bool(r.get('collisions')) for r in rows),
               'not_finished': sum(r.get('line') is not None and r['laps_completed'] < args.laps for r in rows),
               'car_limit_plans': sum(bool(r.get('fallback')) for r in rows),
               'cpu_s': round(sum(r['cpu_s'] for r in rows), 1)}
    report = {**info, 'laps': args.laps, 'racing_line': not args.band, 'summary': summary, 'tracks': rows}
    os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(args.json)), suffix='.tmp')
    with os.fdopen(fd, 'w') as f:
        json.dump(report, f, indent=1)
    os.replace(tmp, args.json)
    print(json.dumps(summary))
    print(f'wrote {args.json}')
    print('result', write_result('bench_tracks', result_rows(summary, rows), command_line(), args.result))
    return 0


def result_rows(summary, rows):
    """Metric rows (project4.evaluation.results) of one benchmark run."""
    ratios = [r['lap_over_reference'] for r in rows if r.get('lap_over_reference') is not None]
    line = [r['lap_over_line_reference'] for r in rows if r.get('lap_over_line_reference') is not None]
    course = next((r for r in rows if r['track'] == 'course'), {})
    clear = [r['min_body_clearance_m'] for r in rows if r.get('min_body_clearance_m') is not None]
    return [metric('Planning', 'tracks lapped clean (hard tracks, the course, the two random tracks)',
                   summary['clean'], 'tracks', target=f"== {summary['tracks']}",
                   note=f"{summary['car_limit_plans']} planned at the car's steering limit; offline, true pose"),
            metric('Planning', 'lap time over the centre line\'s minimum time (worst)', max(ratios) if ratios else None,
                   'x'),
            metric('Planning', "slowest lap over the planned line's minimum time (worst track)",
                   max(line) if line else None, 'x', note='the first lap starts from rest'),
            metric('Planning', "course: slowest lap over the planned line's minimum time",
                   course.get('lap_over_line_reference'), 'x', target='<= 1.10',
                   note=f"line {course.get('line_min_lap_time_s')} s, centre line {course.get('min_lap_time_s')} s "
                        f"at the car's limits; laps {course.get('lap_times_s')} s"),
            metric('Planning', 'least body clearance over the tracks', min(clear) if clear else None, 'm')]


if __name__ == '__main__':
    sys.exit(main())
