#!/usr/bin/env python3
"""Depth camera rendering speed (no ROS), and the ground map's per-frame cost, on the course track.

Renders frames at poses along the course centre line with noise and dropouts (project4.sim.depth_camera;
target >= 100 frames/s at 320x240 on one core) and lays their floor pixels into a GroundMap
(project4.mapping.ground_map). Figures are CPU time (time.process_time). Prints them and writes the result
benchmarks/results/bench_depth_camera.json (project4.evaluation.results).
Usage: bench_depth_camera.py [--frames 300] [--width 320 --height 240] [--result PATH]
"""
import argparse
import dataclasses
import os
import sys
import time

import numpy as np

from project4.evaluation.results import command_line, metric, write_result
from project4.mapping.ground_map import GroundMap
from project4.mapping.simulated_lap import true_lap_poses
from project4.maps import load_map
from project4.maps.floor_texture import load_floor_texture
from project4.sim.depth_camera import LABEL_FLOOR, DepthCamera, DepthCameraConfig
from project4.sim.lidar import RayCaster

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET_FPS = 100.0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument('--frames', type=int, default=300)
    p.add_argument('--width', type=int, default=320)
    p.add_argument('--height', type=int, default=240)
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_depth_camera.json)')
    args, _ = p.parse_known_args(argv)  # run_all.py passes its own arguments to every bench
    grid = load_map(os.path.join(ROOT, 'maps', 'mymap.yaml'))
    texture = load_floor_texture(os.path.join(ROOT, 'maps', 'floor_texture.yaml'))
    config = dataclasses.replace(DepthCameraConfig(), width=args.width, height=args.height)
    camera = DepthCamera(config, RayCaster.from_map(grid), texture)
    _, poses = true_lap_poses(2.5, config.rate)
    poses = poses[np.linspace(0, len(poses) - 1, args.frames).astype(int)]
    rng = np.random.default_rng(0)
    camera.render(poses[0], rng)  # warm-up
    c0 = time.process_time()
    frames = [camera.render(pose, rng) for pose in poses]
    render_s = (time.process_time() - c0) / len(poses)
    ground = GroundMap.like(grid)
    to_base = config.optical_to_base()
    c0 = time.process_time()
    for f in frames:
        x, y, yaw = f.base_pose
        t = np.eye(4)
        t[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
        t[:2, 3] = (x, y)
        ground.add_frame(f.labels == LABEL_FLOOR, f.rgb, f.depth, camera.camera, t @ to_base)
    lay_s = (time.process_time() - c0) / len(frames)
    size = f'{args.width}x{args.height}'
    c = 'Depth camera and ground map'
    rows = [metric(c, f'depth camera rendering at {size}, noise and dropouts on (CPU time, one core)', 1.0 / render_s,
                   'frames/s', target=f'>= {TARGET_FPS:g}'),
            metric(c, f'depth camera share of a core at {config.rate:g} Hz', 100 * render_s * config.rate, '%'),
            metric(c, f'ground map: laying one {size} frame\'s floor pixels', 1.0 / lay_s, 'frames/s')]
    path = write_result('bench_depth_camera', rows, command_line(), args.result)
    print(f'depth camera {size}: {1e3 * render_s:.2f} ms/frame CPU = {1.0 / render_s:.0f} frames/s (target >= '
          f'{TARGET_FPS:g}); at {config.rate:g} Hz {100 * render_s * config.rate:.1f} % of a core')
    print(f'ground map: {1e3 * lay_s:.2f} ms/frame CPU = {1.0 / lay_s:.0f} frames/s; load '
          f'{os.getloadavg()[0]:.2f}; result {os.path.normpath(path)}')
    return 0 if 1.0 / render_s >= TARGET_FPS else 1


if __name__ == '__main__':
    sys.exit(main())
