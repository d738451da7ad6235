#!/usr/bin/env python3
"""Planning figures: set_waypoints, RRT per segment (median / max), smoothing, the whole plan_circuit, on the
course track and on random tracks from the track generator; plus the predicted lap time of the planned path
and the centre-line reference (tools/min_lap_time). Prints one line per map and writes
benchmarks/results/bench_planning.json (project4.evaluation.results)."""
import argparse
import os
import sys
import time

import numpy as np

from project4.control.mission import MainConfig
from project4.control.speed_profile import CAR_LIMITS, lap_time
from project4.evaluation.results import command_line, metric, write_result
from project4.maps import load_map
from project4.planning.circuit import plan_circuit
from project4.planning.map_rotation import RotatedMap
from project4.planning.waypoints import centre_line, set_waypoints

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def maps():
    yield 'maps/mymap.yaml', os.path.join(ROOT, 'maps', 'mymap.yaml'), (-3.5, 12.0, 0.0)
    yield 'course slam_map', os.path.join(ROOT, '..', 'shared', 'data', 'course', 'mymap.yaml'), (-3.5, 12.0, 0.0)
    try:
        from project4.maps.track_generator import TrackConfig, generate_track
    except ImportError:
        return
    import tempfile
    tmp = tempfile.mkdtemp()
    for seed in range(1, 11):
        track = generate_track(np.random.default_rng(seed), TrackConfig())
        yield f'make_track seed {seed}', track.save(os.path.join(tmp, f't{seed}')), tuple(track.start_pose)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_planning.json)')
    args, _ = p.parse_known_args(argv)
    rows, tracks = [], []
    car = CAR_LIMITS                       # the simulated car's limits (tools/min_lap_time)
    drive = MainConfig().speed_config()    # slam_main's speed profile
    limit = MainConfig().kappa_limit
    for name, path, start in maps():
        if not os.path.exists(path):
            print(f'{name}: missing, skipped')
            continue
        rot = RotatedMap.from_occupancy(load_map(path))
        margin = MainConfig().margin * rot.res
        t0 = time.perf_counter()
        wp = set_waypoints(rot, start)
        t_wp = time.perf_counter() - t0
        segs, totals, kmax, cmin = [], [], 0.0, np.inf
        for seed in range(5):
            c = plan_circuit(rot, start, rng=np.random.default_rng(seed))
            segs.extend(c.segment_times)
            totals.append(c.planning_time)
            kmax, cmin = max(kmax, float(np.abs(c.kappa).max())), min(cmin, float(c.clearance.min()))
        planned, length = lap_time(c.path, drive)
        ref, ref_len = lap_time(centre_line(rot, start), car)
        print(f'{name}: {len(wp.points)} waypoints in {1000 * t_wp:.0f} ms; RRT segment median '
              f'{1000 * np.median(segs):.1f} ms, max {1000 * np.max(segs):.1f} ms ({len(segs)} segments); '
              f'plan_circuit median {np.median(totals):.2f} s; path {length:.1f} m, max |kappa| {kmax:.3f} 1/m '
              f'(limit {limit:.3f}), min clearance {cmin:.2f} m (margin {margin:.2f}), smoothed {c.smoothed}; '
              f'predicted lap {planned:.2f} s vs centre-line reference {ref:.2f} s ({ref_len:.1f} m)')
        figures = dict(median=1000 * np.median(segs), kmax=kmax, clearance=cmin, margin=margin,
                       plan=float(np.median(totals)), ratio=planned / ref)
        if name.startswith('make_track'):
            tracks.append(figures)
        else:
            rows += planning_rows(name, figures, limit, planned, ref)
    if tracks:
        worst = {k: max(t[k] for t in tracks) for k in ('median', 'kmax', 'plan', 'ratio')}
        worst['clearance'] = min(t['clearance'] - t['margin'] for t in tracks)
        rows += [metric('Planning', f'{len(tracks)} random tracks (make_track): worst RRT segment median',
                        worst['median'], 'ms'),
                 metric('Planning', 'random tracks: worst max |kappa| of the smoothed path', worst['kmax'], '1/m',
                        target=f'<= {limit:.3f}'),
                 metric('Planning', 'random tracks: least clearance beyond the margin', worst['clearance'], 'm',
                        target='>= 0'),
                 metric('Planning', 'random tracks: worst predicted lap / centre-line reference', worst['ratio'], 'x')]
    print('result', write_result('bench_planning', rows, command_line(), args.result))
    return 0


def planning_rows(name, f, limit, planned, ref):
    """Result rows of one named map: RRT median (issue #4: <= 50 ms on the course), curvature, clearance, lap."""
    c = 'Planning'
    return [metric(c, f'{name}: RRT segment median', f['median'], 'ms', target='<= 50'),
            metric(c, f'{name}: plan_circuit median', f['plan'], 's'),
            metric(c, f'{name}: max |kappa| of the smoothed path', f['kmax'], '1/m', target=f'<= {limit:.3f}'),
            metric(c, f'{name}: min clearance', f['clearance'], 'm', target=f'>= {f["margin"]:.2f}'),
            metric(c, f'{name}: predicted lap of the planned path', planned, 's',
                   note=f'centre-line minimum-time reference {ref:.2f} s')]


if __name__ == '__main__':
    sys.exit(main())
