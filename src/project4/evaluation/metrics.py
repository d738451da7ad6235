"""Localization metrics that need no ground truth: map consistency of the scans and convergence of the cloud.

Map consistency: place every valid beam's endpoint in the map with the estimated pose and count the share
whose endpoint lies within `tolerance` (0.2 m) of an occupied cell (`project4.maps.distance_to_obstacles`).
A well localized robot in a static, well mapped building gets most of its beams onto walls; a wrong pose
gets a share near the share of the map's area close to walls.

Convergence (global localization): the filter has converged at the first update k from which, for at
least `hold` seconds of log time, (a) the particle cloud is concentrated: its heaviest cluster (amcl's
clustering, the estimate) holds at least `MIN_CLUSTER_WEIGHT` (90%) of the weight and that cluster's
position spread (square root of the largest eigenvalue of its position covariance) stays below
`std_threshold` (0.3 m), and (b) the estimate is stable: between consecutive updates it moves as the
odometry says within `jump_threshold` (0.3 m and 0.3 rad), so a cloud that collapses onto a wrong place
and then jumps does not count. (The spread of the whole cloud is reported too; a few stray particles,
e.g. recovery's random ones, inflate it, so it makes a brittle criterion.)
"""
from typing import NamedTuple

import numpy as np

from project4.geometry import compose, relative, wrap_angle
from project4.maps import distance_to_obstacles

NEAR_WALL_TOLERANCE = 0.2  # [m]
STD_THRESHOLD = 0.3  # [m]
JUMP_THRESHOLD = (0.3, 0.3)  # [m], [rad]
HOLD = 5.0  # [s]
MIN_CLUSTER_WEIGHT = 0.9


def cluster_position_std(cov):
    """Spread [m] of clusters from their (..., 3, 3) (x, y, yaw) covariances: sqrt of the largest xy eigenvalue."""
    cov = np.asarray(cov, dtype=np.float64)
    return np.sqrt(np.maximum(np.linalg.eigvalsh(cov[..., :2, :2])[..., -1], 0.0))


def concentrated_spread(cluster_std, cluster_weight, min_weight=MIN_CLUSTER_WEIGHT):
    """(K,) the heaviest cluster's spread [m] where it holds >= min_weight of the weight, +inf elsewhere."""
    return np.where(np.asarray(cluster_weight) >= min_weight, np.asarray(cluster_std, dtype=np.float64), np.inf)


def cloud_position_std(particles, weights=None):
    """Spread [m] of a particle cloud (N, 3): sqrt of the largest eigenvalue of the weighted xy covariance."""
    p = np.asarray(particles, dtype=np.float64)[:, :2]
    w = np.full(p.shape[0], 1.0 / p.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    mean = w @ p
    d = p - mean
    cov = (d * w[:, None]).T @ d
    return float(np.sqrt(max(np.linalg.eigvalsh(cov)[-1], 0.0)))


def beam_endpoints(base_poses, ranges, angles, laser_pose, valid):
    """World endpoints (K, N, 2) [m] of K scans placed at base poses (K, 3); NaN where `valid` (K, N) is False.

    ranges (K, N) [m], angles (N,) [rad] in the laser frame, laser_pose (3,) in the base frame.
    """
    base_poses = np.atleast_2d(np.asarray(base_poses, dtype=np.float64))
    laser = compose(base_poses, np.asarray(laser_pose, dtype=np.float64))  # (K, 3)
    r = np.where(valid, ranges, np.nan)
    heading = laser[:, 2:3] + np.asarray(angles)[None, :]
    return np.stack([laser[:, 0:1] + r * np.cos(heading), laser[:, 1:2] + r * np.sin(heading)], axis=-1)


class NearWallShare(NamedTuple):
    """Share of valid beam endpoints within the tolerance of a wall: overall and per scan (NaN: no valid beam)."""
    share: float
    per_scan: np.ndarray
    beams: int


def near_wall_share(occupancy_map, endpoints, tolerance=NEAR_WALL_TOLERANCE, distance=None):
    """Share of the endpoints (K, N, 2) [m] (NaN = no beam) lying within `tolerance` [m] of an occupied cell.

    `distance`: a precomputed `distance_to_obstacles(occupancy_map)` (computed here if None). Endpoints
    outside the grid count as not near a wall.
    """
    if distance is None:
        distance = distance_to_obstacles(occupancy_map)
    endpoints = np.asarray(endpoints, dtype=np.float64)
    if endpoints.ndim == 2:
        endpoints = endpoints[None]
    present = np.all(np.isfinite(endpoints), axis=-1)
    x = np.where(present, endpoints[..., 0], 0.0)
    y = np.where(present, endpoints[..., 1], 0.0)
    i, j = occupancy_map.world_to_cell(x, y)
    inside = present & occupancy_map.contains(i, j)
    d = np.full(present.shape, np.inf)
    d[inside] = distance[j[inside], i[inside]]
    near = present & (d <= tolerance)
    counts = present.sum(axis=1)
    with np.errstate(invalid='ignore', divide='ignore'):
        per_scan = np.where(counts > 0, near.sum(axis=1) / np.maximum(counts, 1), np.nan)
    total = int(counts.sum())
    return NearWallShare(float(near.sum() / total) if total else float('nan'), per_scan, total)


def log_near_wall_share(occupancy_map, log, base_poses, tolerance=NEAR_WALL_TOLERANCE, distance=None,
                        max_range=None):
    """near_wall_share of a LaserLog's scans placed at base poses (K, 3) in the map frame.

    max_range: also ignore readings beyond this [m] (e.g. the filter's laser_max_range).
    """
    valid = log.valid_mask()
    if max_range is not None:
        valid &= log.ranges <= max_range
    ends = beam_endpoints(base_poses, log.ranges, log.angles, log.laser_pose, valid)
    return near_wall_share(occupancy_map, ends, tolerance, distance)


def estimate_jumps(estimates, odom_poses):
    """(K, 2) disagreement between each estimate step and the odometry step: (distance [m], |angle| [rad]).

    Row 0 is +inf (no previous step).
    """
    est = np.asarray(estimates, dtype=np.float64)
    odom = np.asarray(odom_poses, dtype=np.float64)
    out = np.full((est.shape[0], 2), np.inf)
    if est.shape[0] > 1:
        predicted = compose(est[:-1], relative(odom[:-1], odom[1:]))
        err = relative(predicted, est[1:])
        out[1:, 0] = np.hypot(err[:, 0], err[:, 1])
        out[1:, 1] = np.abs(wrap_angle(err[:, 2]))
    return out


class Convergence(NamedTuple):
    """When global localization converged: update index (-1: never), log time [s] and odometry path [m]
    from the first update, both NaN if it never converged."""
    index: int
    time: float
    distance: float


def convergence(times, cloud_std, estimates, odom_poses, std_threshold=STD_THRESHOLD,
                jump_threshold=JUMP_THRESHOLD, hold=HOLD):
    """The first update from which the cloud stays tight and the estimate stable for `hold` [s] (see module).

    times (K,) [s], cloud_std (K,) [m], estimates (K, 3) and odom_poses (K, 3) at the same updates.
    """
    times = np.asarray(times, dtype=np.float64)
    std = np.asarray(cloud_std, dtype=np.float64)
    jumps = estimate_jumps(estimates, odom_poses)
    good = (std < std_threshold) & (jumps[:, 0] < jump_threshold[0]) & (jumps[:, 1] < jump_threshold[1])
    # the step into update k belongs to k; a window starting at k needs k's own step only if k > 0
    good_from = good.copy()
    good_from[0] = std[0] < std_threshold
    bad_cum = np.concatenate([[0], np.cumsum(~good)])
    end = np.searchsorted(times, times + hold, side='right')  # window [k, end_k)
    bad_in_window = bad_cum[end] - bad_cum[np.arange(times.size) + 1] + (~good_from).astype(int)
    long_enough = times[-1] - times >= hold if times.size else np.zeros(0, bool)
    ok = np.flatnonzero((bad_in_window == 0) & long_enough)
    if ok.size == 0:
        return Convergence(-1, float('nan'), float('nan'))
    k = int(ok[0])
    odom = np.asarray(odom_poses, dtype=np.float64)
    path = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(odom[:, 0]), np.diff(odom[:, 1])))])
    return Convergence(k, float(times[k] - times[0]), float(path[k]))
