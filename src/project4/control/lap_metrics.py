"""Offline scoring of a run from logged trajectories (used by tools/evaluate; no ROS).

Laps: a lap counts when the true trajectory passes every intermediate waypoint in order (within
`visit_radius` of it, or across its gate) and then the start again. Clearance: the car's box (body_length x
body_width, rear overhang behind base_link) sampled on its outline against the map's distance field.
Localization: AMCL poses against the ground truth interpolated at their stamps.
"""
import numpy as np

from project4.geometry import wrap_angle


def count_laps(times, xy, waypoints, visit_radius=1.0, t0=None, start_dir=None, gate_half_width=2.5):
    """(lap end times [s] list, lap durations [s] list) from a true trajectory times (T,), xy (T, 2) and the
    waypoints (N, >=2) whose first and last are the start; the first lap starts at t0 (default times[0]).

    A waypoint is passed when the car comes within visit_radius of it or crosses its gate: the segment of
    half-length gate_half_width through it, across the loop's direction there (the start's: across start_dir
    (2,), e.g. the planned path's tangent next to the start; default from the neighbouring waypoints).
    Waypoints count only in order; passing the start's gate after the last one ends a lap. Fewer than three
    waypoints (no loop was planned) give no lap.
    """
    wps = np.asarray(waypoints, dtype=float)
    wps = wps[:, :2] if wps.ndim == 2 else np.zeros((0, 2))
    xy = np.asarray(xy, dtype=float)
    if len(wps) < 3 or len(times) == 0:
        return [], []
    targets = np.vstack([wps[1:-1], wps[-1:]])
    dirs = np.vstack([wps[2:] - wps[:-2], wps[1:2] - wps[-2:-1]])
    if start_dir is not None:
        dirs[-1] = start_dir
    dirs /= np.maximum(np.hypot(dirs[:, 0], dirs[:, 1]), 1e-9)[:, None]
    rel = xy[:, None, :] - targets[None, :, :]
    along = np.einsum('tkc,kc->tk', rel, dirs)
    across = np.abs(rel[..., 0] * dirs[None, :, 1] - rel[..., 1] * dirs[None, :, 0])
    near = np.hypot(rel[..., 0], rel[..., 1]) <= visit_radius
    crossed = np.zeros_like(near)
    crossed[1:] = (along[:-1] < 0) & (along[1:] >= 0) & (across[1:] <= gate_half_width)
    hit = near | crossed
    ends, durations, k = [], [], 0
    t_start = t0 if t0 is not None else (times[0] if len(times) else 0.0)
    for n in range(len(times)):
        if times[n] < t_start:
            continue
        if hit[n, k]:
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
