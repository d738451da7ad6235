#!/usr/bin/env python3
"""Ground detection (project4.perception, no ROS): speed at 320x240 on one core, and accuracy on a lap.

Frames: the simulator's depth camera (project4.sim.depth_camera defaults: 320x240, 58 deg, noise
0.0016 z^2, 0.5 % dropouts) along one lap of the course centre line at 2.5 m/s, 15 Hz. Speed: process CPU
time of GroundDetector.detect per frame (normals, the floor fit, the per-pixel tests), pinned to one core
with BLAS and OpenCV threads 1, best of --repeats passes; plus the obstacle scan (DepthToScan). Target
>= 60 frames/s. Accuracy as tools/eval_ground_detection (precision >= 0.99, recall >= 0.98, height within
0.01 m, pitch within 0.5 deg). Writes benchmarks/results/bench_ground_detection.json.
Usage: bench_ground_detection.py [--laps 1] [--seed 1] [--repeats 3] [--result PATH]
"""
import argparse
import os
import sys
import time

os.environ.setdefault('OMP_NUM_THREADS', '1')
os.environ.setdefault('OPENBLAS_NUM_THREADS', '1')

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from project4.evaluation.ground_detection_eval import (accuracy_metrics, render_course_frames, score_frames,  # noqa: E402
                                                      summarize)
from project4.evaluation.results import command_line, metric, write_result  # noqa: E402
from project4.perception.config import GroundDetectionConfig  # noqa: E402
from project4.perception.depth_to_scan import DepthToScan  # noqa: E402
from project4.perception.ground_detection import GroundDetector, mount_prior  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def cpu_per_frame(frames, camera_config, config, repeats):
    """Best-of-`repeats` mean CPU time [s] of detect() and of detect() + scan() per frame."""
    detector = GroundDetector(config, camera_config.intrinsics(), np.random.default_rng(0))
    mount = camera_config.optical_to_base()
    prior = mount_prior(config, mount)
    to_scan = DepthToScan(detector.camera, mount, config.scan_angle_increment, config.scan_range_min,
                          config.scan_range_max, config.scan_min_height, config.scan_max_height)
    best_detect = best_total = np.inf
    for _ in range(repeats):
        t_detect = t_scan = 0.0
        for frame in frames:
            c0 = time.process_time()
            res = detector.detect(frame.depth, prior)
            c1 = time.process_time()
            to_scan.scan(res.points, res.heights, res.mask)
            t_detect += c1 - c0
            t_scan += time.process_time() - c1
        best_detect = min(best_detect, t_detect / len(frames))
        best_total = min(best_total, (t_detect + t_scan) / len(frames))
    return best_detect, best_total


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--laps', type=float, default=1.0)
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--repeats', type=int, default=3)
    p.add_argument('--result', default=None, help='result JSON (default benchmarks/results/bench_ground_detection.json)')
    args, _ = p.parse_known_args(argv)
    try:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    except (AttributeError, OSError):
        pass
    cv2.setNumThreads(1)
    config = GroundDetectionConfig()
    frames, camera_config = render_course_frames(2.5, args.laps, args.seed)
    print(f'ground detection: {len(frames)} frames {camera_config.width}x{camera_config.height}, one lap at '
          f'2.5 m/s, {camera_config.rate:g} Hz, seed {args.seed}, one core')
    detect, total = cpu_per_frame(frames, camera_config, config, args.repeats)
    print(f'speed: {1.0 / detect:6.1f} frames/s CPU ({1e3 * detect:.2f} ms/frame) detection; '
          f'{1.0 / total:6.1f} frames/s with the obstacle scan (target >= 60)')
    acc = summarize(score_frames(frames, camera_config, config, args.seed))
    print(f'accuracy: precision {acc["precision"]:.4f} (target >= 0.99, worst frame '
          f'{acc["worst_frame_precision"]:.4f}), recall {acc["recall"]:.4f} (target >= 0.98, worst frame '
          f'{acc["worst_frame_recall"]:.4f}), height error max {1e3 * acc["max_height_error_m"]:.2f} mm '
          f'(target <= 10), pitch error max {acc["max_pitch_error_deg"]:.3f} deg (target <= 0.5), '
          f'fitted in {100 * acc["fitted_share"]:.1f} % of frames')
    c = 'Ground detection'
    size = f'{camera_config.width}x{camera_config.height}'
    rows = [metric(c, f'detection at {size} on one core (CPU time per frame)', 1.0 / detect, 'frames/s',
                   target='>= 60'),
            metric(c, f'detection and the obstacle scan at {size}', 1.0 / total, 'frames/s')]
    rows += accuracy_metrics(acc)
    print('result', write_result('bench_ground_detection', rows, command_line(), args.result))
    return 0


if __name__ == '__main__':
    sys.exit(main())
