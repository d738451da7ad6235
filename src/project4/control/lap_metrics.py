"""Offline scoring of a run from logged trajectories (used by tools/evaluate; no ROS).

Laps: a lap counts when the true trajectory passes within `visit_radius` of every intermediate waypoint in
order and then comes back within `visit_radius` of the start. Clearance: the car's box (body_length x
body_width, rear overhang behind base_link) sampled on its outline against the map's distance field.
Localization: AMCL poses against the ground truth interpolated at their stamps.
"""
import numpy as np

from project4.geometry import wrap_angle


def count_laps(times, xy, waypoints, visit_radius=1.0):
    """(lap end times [s] list, lap durations [s] list) from a true trajectory times (T,), xy (T, 2) and the
    waypoints (N, >=2) whose first and last are the start."""
    wps = np.asarray(waypoints, dtype=float)[:, :2]
    targets = np.vstack([wps[1:-1], wps[-1:]])
    ends, k, t_start = [], 0, times[0] if len(times) else 0.0
    durations = []
    d_all = np.hypot(xy[:, None, 0] - targets[None, :, 0], xy[:, None, 1] - targets[None, :, 1])
    for n in range(len(times)):
        if d_all[n, k] <= visit_radius:
            k += 1
            if k == len(targets):
                ends.append(float(times[n]))
                durations.append(float(times[n] - t_start))
                t_start = times[n]
                k = 0
    return ends, durations


def footprint_points(poses, length=0.5, width=0.3, rear_overhang=0.0875, n=6):
    """(T, 4n, 2) points on the outline of the car box at each base_link pose (T, 3)."""
    poses = np.asarray(poses, dtype=float)
    x0, x1, h = -rear_overhang, length - rear_overhang, width / 2
    t = np.linspace(0, 1, n, endpoint=False)
    outline = np.vstack([np.column_stack([x0 + t * (x1 - x0), np.full(n, -h)]),
                         np.column_stack([np.full(n, x1), -h + t * 2 * h]),
                         np.column_stack([x1 - t * (x1 - x0), np.full(n, h)]),
                         np.column_stack([np.full(n, x0), h - t * 2 * h])])
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    px = poses[:, 0:1] + c * outline[None, :, 0] - s * outline[None, :, 1]
    py = poses[:, 1:2] + s * outline[None, :, 0] + c * outline[None, :, 1]
    return np.stack([px, py], axis=-1)


def min_clearance(occupancy_map, dist, poses):
    """Smallest distance [m] from the car's outline to a wall over poses (T, 3); dist: (H, W) field [m]."""
    if len(poses) == 0:
        return float('nan')
    pts = footprint_points(poses).reshape(-1, 2)
    i, j = occupancy_map.world_to_cell(pts[:, 0], pts[:, 1])
    inside = occupancy_map.contains(i, j)
    vals = np.zeros(len(pts))
    vals[inside] = dist[j[inside], i[inside]]
    return float(vals.min())


def localization_errors(truth_t, truth_pose, est_t, est_pose):
    """(rmse [m], max [m], yaw rmse [deg]) of estimates against the truth interpolated at their times."""
    truth_t = np.asarray(truth_t, dtype=float)
    est_t = np.asarray(est_t, dtype=float)
    if len(est_t) == 0 or len(truth_t) < 2:
        return float('nan'), float('nan'), float('nan')
    keep = (est_t >= truth_t[0]) & (est_t <= truth_t[-1])
    est_t, est_pose = est_t[keep], np.asarray(est_pose)[keep]
    if len(est_t) == 0:
        return float('nan'), float('nan'), float('nan')
    tx = np.interp(est_t, truth_t, truth_pose[:, 0])
    ty = np.interp(est_t, truth_t, truth_pose[:, 1])
    tyaw = np.interp(est_t, truth_t, np.unwrap(truth_pose[:, 2]))
    err = np.hypot(est_pose[:, 0] - tx, est_pose[:, 1] - ty)
    yaw = wrap_angle(est_pose[:, 2] - tyaw)
    return float(np.sqrt(np.mean(err ** 2))), float(err.max()), float(np.degrees(np.sqrt(np.mean(yaw ** 2))))
