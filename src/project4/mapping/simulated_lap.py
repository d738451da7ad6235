"""A simulated lap of the course track for offline SLAM evaluation: true poses, noisy odometry, scans.

The car follows project4.maps.course_track.centerline at constant speed, heading along the tangent;
scans come from the simulator's exact ray caster (project4.sim.lidar) with its Hokuyo model at the
laser's true pose. Odometry integrates the true increments with wheel-encoder-like errors: a scale
error on distance and on turn plus white noise per step, which drifts about 0.8 m per lap with the
defaults. Ground truth is for evaluation only.
"""
from typing import NamedTuple

import numpy as np

from project4.geometry import compose, relative, wrap_angle
from project4.datasets.laser_log import LaserLog
from project4.maps.course_track import course_map, centerline
from project4.sim.lidar import Lidar, LidarModel, RayCaster

LASER_POSE = np.array([0.265, 0.0, 0.0])  # racecar Hokuyo in base_link [m, m, rad]


class SimulatedLap(NamedTuple):
    """log: LaserLog with the noisy odometry poses; truth: (K, 3) true base poses in the map frame."""
    log: LaserLog
    truth: np.ndarray


def true_lap_poses(speed=2.0, rate=40.0, laps=1.0):
    """(times (K,), poses (K, 3)) along the course centre line at `speed` [m/s], sampled at `rate` [Hz]."""
    line = centerline(0.02)
    closed = np.vstack([line, line[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    length = s[-1]
    t = np.arange(0.0, laps * length / speed, 1.0 / rate)
    d = (speed * t) % length
    x = np.interp(d, s, closed[:, 0])
    y = np.interp(d, s, closed[:, 1])
    ahead = (d + 0.1) % length
    xa, ya = np.interp(ahead, s, closed[:, 0]), np.interp(ahead, s, closed[:, 1])
    theta = np.arctan2(ya - y, xa - x)
    return t, np.stack([x, y, theta], axis=1)


def noisy_odometry(truth, rng, scale_error=0.01, turn_error=0.01, trans_noise=0.002, rot_noise=0.002):
    """Dead-reckoned poses (K, 3) in an odom frame starting at truth[0], from noisy true increments."""
    inc = relative(truth[:-1], truth[1:])
    n = inc.shape[0]
    ds = np.hypot(inc[:, 0], inc[:, 1])
    noisy = inc.copy()
    noisy[:, 0] = inc[:, 0] * (1 + scale_error) + rng.normal(0, 1, n) * trans_noise * np.sqrt(ds)
    noisy[:, 2] = inc[:, 2] * (1 + turn_error) + rng.normal(0, 1, n) * rot_noise * np.sqrt(ds)
    odom = np.empty_like(truth)
    odom[0] = truth[0]
    for k in range(n):  # integration is sequential by nature
        odom[k + 1] = compose(odom[k], noisy[k])
    odom[:, 2] = wrap_angle(odom[:, 2])
    return odom


def simulate_lap(rng, speed=2.0, rate=40.0, laps=1.0, num_beams=1081, range_noise_std=0.01, **odom_noise):
    """A SimulatedLap on the course track (see the module docstring)."""
    t, truth = true_lap_poses(speed, rate, laps)
    model = LidarModel(num_beams=num_beams, range_noise_std=range_noise_std)
    lidar = Lidar(RayCaster.from_map(course_map()), model)
    laser = compose(truth, LASER_POSE)
    ranges = np.stack([lidar.scan(p, rng) for p in laser]).astype(np.float64)
    odom = noisy_odometry(truth, rng, **odom_noise)
    log = LaserLog(t, odom, ranges, model.angle_min, model.angle_increment, model.range_min,
                   model.range_max, LASER_POSE, f'course lap {speed} m/s')
    return SimulatedLap(log, truth)
