"""Offline AMCL replay of a LaserLog: the library's `AmclFilter` (the node's code) fed scan by scan.

Nothing waits for a clock, so a replay runs as fast as the filter computes. At every scan the replay
records what the ROS system would report: the pose estimate map->odom (+) odom (map->odom changes only
when the filter publishes a new estimate, as amcl's tf), the particle cloud's spread and size, and whether
the filter ran. `summarize` turns that into the figures of a run (metrics.py defines them).
"""
import time
from typing import NamedTuple

import numpy as np

from project4.config_values import config_from_values
from project4.evaluation.metrics import (HOLD, JUMP_THRESHOLD, MIN_CLUSTER_WEIGHT, NEAR_WALL_TOLERANCE,
                                         STD_THRESHOLD, cloud_position_std, cluster_position_std,
                                         concentrated_spread, convergence, log_near_wall_share)
from project4.geometry import compose
from project4.laser_scan import LaserScan
from project4.localization import AmclConfig, AmclFilter, make_laser_model
from project4.maps import distance_to_obstacles


# amcl parameters for the two real logs (everything else keeps AmclConfig's defaults). Both robots are
# differential drives; the corrected model takes standard deviations, so its alphas are small. More
# frequent updates (0.1 m / 0.2 rad) and resampling at every update speed up global localization.
COMMON_PARAMS = dict(odom_model_type='diff-corrected', odom_alpha1=0.05, odom_alpha2=0.05, odom_alpha3=0.05,
                     odom_alpha4=0.05, laser_max_beams=60, update_min_d=0.1, update_min_a=0.2,
                     resample_interval=1)
# Wean Hall: 20000 particles over ~480 m^2 of free space; odometry noise 0.1.
WEAN_PARAMS = dict(COMMON_PARAMS, max_particles=20000, min_particles=500, laser_max_range=20.0,
                   odom_alpha1=0.1, odom_alpha2=0.1, odom_alpha3=0.1, odom_alpha4=0.1)
TURTLEBOT4_PARAMS = dict(COMMON_PARAMS, max_particles=2000, min_particles=500)
# TurtleBot4 bag: the rough initial pose is the first odometry pose taken as a map pose (map->odom =
# identity), about 0.55 m and 2 degrees off the pose a brute-force scan-to-map search finds
# ((6.9, -8.4, 1.75)), with this initial spread.
TURTLEBOT4_INITIAL_STD = (0.5, 0.5, 0.25)  # [m, m, rad]


def make_config(base, **overrides):
    """AmclConfig from a parameter dict (WEAN_PARAMS, TURTLEBOT4_PARAMS) and overrides, validated."""
    return config_from_values(AmclConfig, dict(base, **overrides))


class ReplayResult(NamedTuple):
    """Per scan (K of them): times (K,) [s], odom_poses (K, 3), estimates (K, 3) in the map frame,
    cloud_std (K,) [m] spread of the whole cloud, n_particles (K,), updated (K,) bool; wall_time [s] of the
    whole replay; cluster_std (K,) [m] and cluster_weight (K,) of the heaviest cluster (the estimate)."""
    times: np.ndarray
    odom_poses: np.ndarray
    estimates: np.ndarray
    cloud_std: np.ndarray
    n_particles: np.ndarray
    updated: np.ndarray
    wall_time: float
    cluster_std: np.ndarray = None
    cluster_weight: np.ndarray = None


def replay_log(log, occupancy_map, config=None, rng=None, initial='global', laser_options=None):
    """Run AmclFilter over every scan of `log`; returns a ReplayResult.

    initial: 'global' (uniform over free space, amcl's global_localization) or (mean (3,), cov (3, 3)) in
    the map frame. config: an AmclConfig (default: amcl's defaults); rng: np.random.Generator;
    laser_options: options of the laser model (`make_laser_model(map, config, **options)`; None: defaults).
    """
    config = config or AmclConfig()
    laser = None if not laser_options else make_laser_model(occupancy_map, config, **laser_options)
    filt = AmclFilter(occupancy_map, config, rng=rng if rng is not None else np.random.default_rng(0),
                      laser_model=laser)
    if isinstance(initial, str):
        if initial != 'global':
            raise ValueError(f"initial must be 'global' or (mean, cov), got {initial!r}")
        filt.global_localization()
    else:
        mean, cov = initial
        filt.initialize(mean, cov)
    k = len(log)
    estimates = np.zeros((k, 3))
    cloud = np.zeros(k)
    counts = np.zeros(k, dtype=np.int64)
    updated = np.zeros(k, dtype=bool)
    c_std = np.zeros(k)
    c_weight = np.zeros(k)
    map_to_odom = None
    spread = cloud_position_std(filt.particles, filt.weights)
    start = time.perf_counter()
    for s in range(k):
        odom = log.odom_poses[s]
        result = filt.update(odom, LaserScan.of_log(log, s), log.laser_pose)
        if result.estimate is not None or map_to_odom is None:
            map_to_odom = filt.map_to_odom(odom)
        if result.updated:
            spread = cloud_position_std(filt.particles, filt.weights)
        estimates[s] = compose(map_to_odom, odom)
        cloud[s] = spread
        c_std[s] = cluster_position_std(filt.estimate.cluster_cov)
        c_weight[s] = filt.estimate.weight
        counts[s] = filt.n_particles
        updated[s] = result.updated
    wall = time.perf_counter() - start
    return ReplayResult(log.times.copy(), log.odom_poses.copy(), estimates, cloud, counts, updated, wall,
                        c_std, c_weight)


def summarize(result, log, occupancy_map, distance=None, global_start=True, tolerance=NEAR_WALL_TOLERANCE,
              std_threshold=STD_THRESHOLD, jump_threshold=JUMP_THRESHOLD, hold=HOLD, max_range=None,
              min_cluster_weight=MIN_CLUSTER_WEIGHT):
    """The figures of a replay as a dict (units in the keys).

    Convergence (metrics.convergence) only for a global start; the near-wall share is over the scans
    from convergence on (global) or over all scans (tracking), with the estimated poses.
    """
    if distance is None:
        distance = distance_to_obstacles(occupancy_map)
    out = {'log': log.name, 'scans': len(log), 'log_time_s': log.duration,
           'odom_path_m': float(log.travelled()[-1]) if len(log) else 0.0,
           'filter_updates': int(result.updated.sum()), 'wall_time_s': result.wall_time,
           'updates_per_s': float(result.updated.sum() / result.wall_time) if result.wall_time > 0 else float('nan'),
           'realtime_factor': log.duration / result.wall_time if result.wall_time > 0 else float('nan'),
           'particles_first': int(result.n_particles[0]) if len(log) else 0,
           'particles_last': int(result.n_particles[-1]) if len(log) else 0,
           'cloud_std_last_m': float(result.cloud_std[-1]) if len(log) else float('nan'),
           'cluster_std_last_m': float(result.cluster_std[-1]) if len(log) else float('nan'),
           'cluster_weight_last': float(result.cluster_weight[-1]) if len(log) else float('nan')}
    first = 0
    if global_start:
        spread = concentrated_spread(result.cluster_std, result.cluster_weight, min_cluster_weight)
        c = convergence(result.times, spread, result.estimates, result.odom_poses, std_threshold,
                        jump_threshold, hold)
        out.update({'converged': c.index >= 0, 'convergence_index': c.index, 'convergence_time_s': c.time,
                    'convergence_distance_m': c.distance})
        # diagnostics: when the cloud first got concentrated at all, and how often it stayed so afterwards
        tight = np.flatnonzero(spread < std_threshold)
        path = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(result.odom_poses[:, :2], axis=0).T))])
        out['first_tight_time_s'] = float(result.times[tight[0]] - result.times[0]) if tight.size else float('nan')
        out['first_tight_distance_m'] = float(path[tight[0]]) if tight.size else float('nan')
        first = c.index if c.index >= 0 else len(log)
        if first < len(log):
            out['tight_share_after_convergence'] = float(np.mean(spread[first:] < std_threshold))
    if first < len(log):
        keep = slice(first, None)
        share = log_near_wall_share(occupancy_map, log.take(keep), result.estimates[keep], tolerance, distance,
                                    max_range)
        out.update({'near_wall_share': share.share, 'near_wall_beams': share.beams,
                    'near_wall_share_min_scan': float(np.nanmin(share.per_scan)),
                    'near_wall_share_median_scan': float(np.nanmedian(share.per_scan))})
    else:
        out.update({'near_wall_share': float('nan'), 'near_wall_beams': 0})
    out['near_wall_tolerance_m'] = tolerance
    return out


def replay_metrics(summary, label, component='AMCL on real logs'):
    """Result rows (project4.evaluation.results) of a `summarize` dict; `label` names the run in each row.

    A global start must converge before the log ends (issue #19: every CMU Wean log converges); null = never."""
    from project4.evaluation.results import metric

    def finite(key):
        v = summary.get(key)
        return float(v) if v is not None and np.isfinite(v) else None
    rows = []
    if 'convergence_time_s' in summary:
        rows.append(metric(component, f'{label}: converged after (log time)', finite('convergence_time_s'), 's',
                           target=f'<= {summary["log_time_s"]:.0f}', note=f'{summary["convergence_distance_m"]:.1f} m of odometry'
                           if finite('convergence_distance_m') is not None else 'never converged'))
    rows += [metric(component, f'{label}: beams within 0.2 m of a wall' +
                    (' after convergence' if 'convergence_time_s' in summary else ''), finite('near_wall_share'), ''),
             metric(component, f'{label}: filter updates per wall second', finite('updates_per_s'), 'updates/s',
                    note=f'log {summary["log_time_s"]:.0f} s in {summary["wall_time_s"]:.1f} s wall')]
    return rows
