"""The ground detector measured on simulated drives around the course track, offline (no ROS).

The car follows the course centre line (project4.scan_matching.evaluation.course_lap) at `speed`; the
simulator's depth camera (project4.sim.depth_camera, its default config: 320x240, 58 deg, noise growing with
depth^2, dropouts) renders a frame at its rate at each pose; the detector (project4.perception) runs on the
depth image with the mount's prior plane. Scores against the simulator's labels, over the pixels with a
depth reading: ground precision and recall (summed over the frames, and the worst frame's), and the
implied camera height and pitch against the mount. Speed: process CPU time per detect() call.
"""
from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from project4.maps import load_map
from project4.perception.config import GroundDetectionConfig
from project4.perception.ground_detection import GroundDetector, mount_prior
from project4.scan_matching.evaluation import course_lap, project_root
from project4.sim.depth_camera import LABEL_FLOOR, DepthCamera, DepthCameraConfig, default_floor_texture
from project4.sim.lidar import RayCaster


class FrameScore(NamedTuple):
    true_positive: int
    false_positive: int
    false_negative: int
    height_error: float     # [m] implied camera height minus the mount's
    pitch_error: float      # [rad]
    roll_error: float       # [rad]
    fitted: bool
    cpu_time: float         # [s] of detect()


def render_course_frames(speed=2.5, laps=1.0, seed=1, camera_config=DepthCameraConfig(), map_yaml=None):
    """(frames [CameraFrame], camera_config): the depth camera along `laps` of the course at `speed`."""
    occupancy_map = load_map(map_yaml or f'{project_root()}/maps/mymap.yaml')
    camera = DepthCamera(camera_config, RayCaster.from_map(occupancy_map), default_floor_texture(occupancy_map))
    trajectory = course_lap(speed, camera_config.rate, laps)
    rng = np.random.default_rng(seed)
    return [camera.render(pose, rng) for pose in trajectory.poses], camera_config


def score_frames(frames, camera_config, config=GroundDetectionConfig(), seed=1):
    """[FrameScore] of the detector on each frame."""
    detector = GroundDetector(config, camera_config.intrinsics(), np.random.default_rng(seed))
    prior = mount_prior(config, camera_config.optical_to_base())
    scores = []
    for frame in frames:
        c0 = time.process_time()
        res = detector.detect(frame.depth, prior)
        cpu = time.process_time() - c0
        truth = (frame.labels == LABEL_FLOOR) & np.isfinite(frame.depth)
        tp = int(np.count_nonzero(res.mask & truth))
        scores.append(FrameScore(tp, int(np.count_nonzero(res.mask)) - tp, int(np.count_nonzero(truth)) - tp,
                                 res.height - camera_config.camera_z, res.pitch - camera_config.camera_pitch,
                                 res.roll, res.status == '', cpu))
    return scores


def summarize(scores):
    """A dict of the figures over all frames (JSON-ready)."""
    s = np.array([[f.true_positive, f.false_positive, f.false_negative] for f in scores], dtype=float)
    tp, fp, fn = s.sum(axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        frame_precision = s[:, 0] / (s[:, 0] + s[:, 1])
        frame_recall = s[:, 0] / (s[:, 0] + s[:, 2])
    cpu = np.array([f.cpu_time for f in scores])
    return {
        'frames': len(scores),
        'precision': tp / (tp + fp), 'recall': tp / (tp + fn),
        'worst_frame_precision': float(np.nanmin(frame_precision)),
        'worst_frame_recall': float(np.nanmin(frame_recall)),
        'max_height_error_m': float(np.max(np.abs([f.height_error for f in scores]))),
        'max_pitch_error_deg': float(np.degrees(np.max(np.abs([f.pitch_error for f in scores])))),
        'max_roll_error_deg': float(np.degrees(np.max(np.abs([f.roll_error for f in scores])))),
        'fitted_share': float(np.mean([f.fitted for f in scores])),
        'cpu_ms_mean': 1e3 * float(cpu.mean()), 'cpu_ms_p95': 1e3 * float(np.percentile(cpu, 95)),
        'frames_per_s_cpu': 1.0 / float(cpu.mean()),
    }


def accuracy_metrics(summary, component='Ground detection'):
    """Result rows (project4.evaluation.results) of a `summarize` dict, with issue #21's targets."""
    from project4.evaluation.results import metric
    return [metric(component, 'ground pixel precision against the labels', summary['precision'], '',
                   target='>= 0.99', note=f'worst frame {summary["worst_frame_precision"]:.4f}'),
            metric(component, 'ground pixel recall against the labels', summary['recall'], '', target='>= 0.98',
                   note=f'worst frame {summary["worst_frame_recall"]:.4f}'),
            metric(component, 'implied camera height, max error against the mount',
                   1e3 * summary['max_height_error_m'], 'mm', target='<= 10'),
            metric(component, 'implied camera pitch, max error against the mount', summary['max_pitch_error_deg'],
                   'deg', target='<= 0.5'),
            metric(component, 'frames with a fitted floor plane', 100 * summary['fitted_share'], '%')]
