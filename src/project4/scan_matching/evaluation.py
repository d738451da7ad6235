"""Offline evaluation of the laser odometry on simulated laps (used by tools/eval_scan_matcher, benchmarks, tests).

A lap: the car follows a closed centre line at constant speed, sampled at the scan rate; its heading is
the line's tangent (so the yaw rate steps up in the filleted corners, as when a car turns in). Scans are
exact ray casts (project4.sim.lidar) from the laser pose (base (+) (0.265, 0, 0)) plus the lidar model's
Gaussian range noise. Optional simulated IMU yaw increments and wheel-odometry increments carry noise.
"""
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from project4.geometry import compose, relative, wrap_angle
from project4.scan_matching.config import LaserScanMatcherConfig
from project4.laser_scan import LaserScan
from project4.scan_matching.keyframe_odometry import KeyframeOdometry

BASE_TO_LASER = np.array([0.265, 0.0, 0.0])   # racecar Hokuyo mount (x, y, yaw) in base_link


def project_root():
    """The repository root (three levels above this package's directory)."""
    import os
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', '..'))


def load_yaml_config(path=None, **overrides):
    """LaserScanMatcherConfig from a YAML file (default config/laser_scan_matcher.yaml, what the launch
    file runs) plus keyword overrides; keys that are not parameters are ignored."""
    import os
    import dataclasses
    import yaml
    path = path or os.path.join(project_root(), 'config', 'laser_scan_matcher.yaml')
    with open(path) as f:
        values = yaml.safe_load(f) or {}
    names = set(LaserScanMatcherConfig.parameter_names())
    values = {k: (tuple(v) if isinstance(v, list) else v) for k, v in values.items() if k in names}
    values.update(overrides)
    return dataclasses.replace(LaserScanMatcherConfig(), **values).validate()


class Trajectory(NamedTuple):
    """Ground truth: times (T,) [s] and base poses (T, 3) in the world frame."""
    times: np.ndarray
    poses: np.ndarray


def loop_trajectory(loop_xy, speed=2.5, rate=40.0, laps=1.0, start_time=0.0, start_distance=0.0):
    """Constant-speed drive along a closed polyline loop_xy (N, 2) [m]: a Trajectory sampled at `rate` [Hz].

    The drive begins start_distance [m] along the loop from its first point (wrapping around).
    """
    pts = np.asarray(loop_xy, dtype=float)
    closed = np.vstack([pts, pts[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    length = s[-1]
    n = int(np.floor(laps * length / speed * rate)) + 1
    t = np.arange(n) / rate
    dist = (start_distance + speed * t) % length
    x = np.interp(dist, s, closed[:, 0])
    y = np.interp(dist, s, closed[:, 1])
    # heading: tangent of the loop, from points a little ahead and behind (smooth through the polyline)
    h = 0.05
    ahead, behind = (dist + h) % length, (dist - h) % length
    dx = np.interp(ahead, s, closed[:, 0]) - np.interp(behind, s, closed[:, 0])
    dy = np.interp(ahead, s, closed[:, 1]) - np.interp(behind, s, closed[:, 1])
    return Trajectory(t + start_time, np.column_stack([x, y, np.arctan2(dy, dx)]))


def course_lap(speed=2.5, rate=40.0, laps=1.0):
    """A lap of the course track's centre line (project4.maps.course_track), starting near COURSE_START."""
    from project4.maps.course_track import centerline
    return loop_trajectory(centerline(0.02), speed, rate, laps)


def course_walls(map_yaml=None):
    """A RayCaster of the course map: `map_yaml` if given, else maps/mymap.yaml when present, else the
    drawn course_track.course_map()."""
    import os
    from project4.sim.lidar import RayCaster
    if map_yaml is None:
        candidate = os.path.join(project_root(), 'maps', 'mymap.yaml')
        map_yaml = candidate if os.path.exists(candidate) else None
    if map_yaml is not None:
        from project4.maps import load_map
        return RayCaster.from_map(load_map(map_yaml))
    from project4.maps.course_track import course_map
    return RayCaster.from_map(course_map())


@dataclass
class SimulatedSensors:
    """Scans, IMU yaw increments and wheel-odometry increments along a Trajectory.

    imu_yaw_delta (T,) [rad] and odom_delta (T, 3) hold the motion since the previous sample (row 0 zero).
    """
    scans: list
    imu_yaw_delta: np.ndarray
    odom_delta: np.ndarray


def simulate_sensors(trajectory, caster, rng, lidar_model=None, imu_rate_noise=0.01, imu_bias=0.002,
                     odom_noise=0.02, clutter=0.0):
    """Simulate the sensors along `trajectory`.

    caster: project4.sim.lidar.RayCaster; lidar_model: LidarModel (default: the sim's defaults, 1081 beams,
    0.01 m noise). imu_rate_noise [rad/s] white noise and imu_bias [rad/s] constant bias on the yaw rate;
    odom_noise: relative std of the wheel-odometry translation and rotation increments. clutter: fraction
    of beams per scan replaced by a return uniformly short of the wall (people, legs, spurious echoes).
    """
    from project4.sim.lidar import Lidar, LidarModel
    model = lidar_model or LidarModel()
    lidar = Lidar(caster, model)
    angles = model.angles
    scans = []
    for t, pose in zip(trajectory.times, trajectory.poses):       # one vectorized ray cast per scan
        laser = compose(pose, BASE_TO_LASER)
        ranges = lidar.scan(laser, rng).astype(np.float64)
        if clutter > 0:
            hit = np.flatnonzero(rng.random(len(ranges)) < clutter)
            ranges[hit] = rng.uniform(model.range_min, np.minimum(ranges[hit], model.range_max))
        scans.append(LaserScan.from_angles(ranges, angles, model.range_min, model.range_max, t))
    inc = relative(trajectory.poses[:-1], trajectory.poses[1:])
    dt = np.diff(trajectory.times)
    imu = np.zeros(len(trajectory.times))
    imu[1:] = inc[:, 2] + (imu_bias + rng.normal(0.0, imu_rate_noise, len(dt))) * dt
    odom = np.zeros((len(trajectory.times), 3))
    odom[1:] = inc * (1.0 + rng.normal(0.0, odom_noise, inc.shape))
    return SimulatedSensors(scans, imu, odom)


class LapResult(NamedTuple):
    """Figures of one run: drift_percent (final position error / distance * 100), heading_drift_deg_per_10m,
    max_error [m] (position, over the run), final_error [m], distance [m], scans_per_second (matcher only),
    fallbacks, degenerate (scans with a degenerate direction), estimate (T, 3) world-frame base poses."""
    drift_percent: float
    heading_drift_deg_per_10m: float
    max_error: float
    final_error: float
    distance: float
    scans_per_second: float
    fallbacks: int
    degenerate: int
    estimate: np.ndarray


def run_odometry(trajectory, sensors, config=None, use_imu=False, use_odom=False):
    """Run KeyframeOdometry over simulated sensors; compare with the ground truth. Returns a LapResult."""
    config = config or load_yaml_config()
    odo = KeyframeOdometry(config, BASE_TO_LASER)
    start = trajectory.poses[0]
    est = np.zeros_like(trajectory.poses)
    elapsed = 0.0
    for k, scan in enumerate(sensors.scans):
        t0 = time.perf_counter()
        up = odo.process(scan, sensors.imu_yaw_delta[k] if use_imu and k else None,
                     sensors.odom_delta[k] if use_odom and k else None)
        elapsed += time.perf_counter() - t0
        est[k] = compose(start, up.pose)
    err = np.hypot(*(est[:, :2] - trajectory.poses[:, :2]).T)
    distance = float(np.sum(np.hypot(*np.diff(trajectory.poses[:, :2], axis=0).T)))
    heading_err = abs(float(wrap_angle(est[-1, 2] - trajectory.poses[-1, 2])))
    return LapResult(100.0 * err[-1] / max(distance, 1e-9), np.degrees(heading_err) * 10.0 / max(distance, 1e-9),
                     float(err.max()), float(err[-1]), distance, len(sensors.scans) / max(elapsed, 1e-9),
                     odo.stats.fallbacks, odo.stats.degenerate, est)


def format_result(name, r):
    """One line of figures for a LapResult."""
    return (f'{name:<22} drift {r.drift_percent:6.3f} % of {r.distance:5.1f} m | heading drift '
            f'{r.heading_drift_deg_per_10m:6.3f} deg/10 m | max error {r.max_error:6.3f} m | '
            f'{r.scans_per_second:6.1f} scans/s | fallbacks {r.fallbacks} | degenerate {r.degenerate}')


def relative_pose_error(reference, estimate, segment=10.0):
    """Errors of the motion over every path segment of `segment` [m] (reference path length).

    reference, estimate: (K, 3) poses. Returns (translation error [% of segment] (M,), heading error
    [deg per segment] (M,)) for the M start points that have a segment ahead.
    """
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(reference[:, :2], axis=0).T))])
    i = np.arange(len(s))
    j = np.searchsorted(s, s + segment)
    ok = j < len(s)
    i, j = i[ok], j[ok]
    d_ref = relative(reference[i], reference[j])
    d_est = relative(estimate[i], estimate[j])
    err = relative(d_ref, d_est)
    length = s[j] - s[i]
    return 100.0 * np.hypot(err[:, 0], err[:, 1]) / length, np.degrees(np.abs(err[:, 2])) * segment / length


def lap_metrics(mode, r, inputs, scan_only, component='Scan matcher'):
    """Result rows (project4.evaluation.results) of a LapResult with issue #3's targets.

    mode: the mode's name; inputs: what the lap was (speed, noise, ...), both put in the rows' names. The scan-only
    maximum error carries ROS laser_scan_matcher's figure on a recorded course lap as its anchor."""
    from project4.evaluation.results import metric
    rows = [metric(component, f'{mode}, {inputs}: translation drift', r.drift_percent, '% of distance',
                   target='<= 1'),
            metric(component, f'{mode}, {inputs}: heading drift', r.heading_drift_deg_per_10m, 'deg / 10 m',
                   target='<= 1')]
    if scan_only:
        rows.append(metric(component, f'{mode}, {inputs}: max position error', r.max_error, 'm', target='<= 1',
                           anchor=('ROS laser_scan_matcher (CSM 0.4.0), recorded lap at 2 m/s', 22)))
    else:
        rows.append(metric(component, f'{mode}, {inputs}: max position error', r.max_error, 'm'))
    return rows
