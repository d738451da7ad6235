"""How well a SLAM map's walls agree with a true map's walls (both project4.maps.OccupancyMap, same frame).

found: the fraction of the true map's visible wall cells (occupied cells with a free 4-neighbour) that
have a wall cell of the SLAM map within `tolerance` cells (Chebyshev distance, on the true map's grid);
spurious-free: the fraction of the SLAM map's wall cells that lie within `tolerance` cells of a true
wall (occupied) cell. The SLAM map's cells are carried onto the true grid by their centres.
aligned_wall_agreement first moves the SLAM map by the small rigid transform that fits it best: it
scores the map's shape, not where its frame was anchored (a SLAM map frame is fixed by the odometry at
the first scan, so an odometry error before the map existed moves the whole map rigidly).
"""
from typing import NamedTuple

import numpy as np
from scipy import ndimage


class WallAgreement(NamedTuple):
    """found [0..1], precise [0..1], true wall cells, SLAM wall cells."""
    found: float
    precise: float
    n_true: int
    n_slam: int


def visible_walls(true_map):
    """(H, W) bool: occupied cells of true_map with a free 4-neighbour."""
    occ = true_map.occupied
    free = true_map.free
    near_free = ndimage.binary_dilation(free, structure=ndimage.generate_binary_structure(2, 1))
    return occ & near_free


def wall_agreement(slam_map, true_map, tolerance=1):
    """WallAgreement of slam_map against true_map (see the module docstring)."""
    jj, ii = np.nonzero(slam_map.occupied)
    x, y = slam_map.cell_to_world(ii, jj)
    return _agreement(np.asarray(x, dtype=float), np.asarray(y, dtype=float), true_map, tolerance)


def aligned_wall_agreement(slam_map, true_map, tolerance=1, max_shift=0.3, max_rotation=0.02):
    """(WallAgreement after alignment, (dx [m], dy [m], dtheta [rad])) of slam_map against true_map.

    The SLAM map's wall cell centres are moved by every rigid transform (rotation about the centroid of
    the SLAM walls, then translation) of a grid within +-max_shift [m] (one cell steps) and +-max_rotation
    [rad] (steps turning the farthest wall by half a cell); the transform with the least mean distance of the
    SLAM walls to the nearest true wall (capped at tolerance + 1 cells) is scored as wall_agreement does.
    """
    jj, ii = np.nonzero(slam_map.occupied)
    x, y = slam_map.cell_to_world(ii, jj)
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size == 0:
        return _agreement(x, y, true_map, tolerance), (0.0, 0.0, 0.0)
    cx, cy = x.mean(), y.mean()
    res = true_map.resolution
    cap = (tolerance + 1) * res
    dist = np.minimum(ndimage.distance_transform_edt(~true_map.occupied) * res, cap)   # [m] to a true wall
    reach = max(float(np.hypot(x - cx, y - cy).max()), res)
    shifts = np.arange(-np.floor(max_shift / res), np.floor(max_shift / res) + 1) * res
    rot_step = 0.5 * res / reach
    rots = np.arange(-np.floor(max_rotation / rot_step), np.floor(max_rotation / rot_step) + 1) * rot_step
    best, best_t = -np.inf, (0.0, 0.0, 0.0)
    for r in rots:   # one batch of every shift per rotation
        c, s = np.cos(r), np.sin(r)
        rx = cx + c * (x - cx) - s * (y - cy)
        ry = cy + s * (x - cx) + c * (y - cy)
        gx = rx[None, None, :] + shifts[:, None, None]
        gy = ry[None, None, :] + shifts[None, :, None]
        ti, tj = true_map.world_to_cell(gx, gy)
        inside = true_map.contains(ti, tj)
        score = -np.where(inside, dist[np.where(inside, tj, 0), np.where(inside, ti, 0)], cap).mean(axis=-1)
        # ties (a move within the cells) go to the smallest move
        score = score - 1e-9 * (abs(r) / rot_step + np.abs(shifts)[:, None] / res + np.abs(shifts)[None, :] / res)
        k = np.unravel_index(int(np.argmax(score)), score.shape)
        if score[k] > best:
            best = float(score[k])
            best_t = (float(shifts[k[0]]), float(shifts[k[1]]), float(r))
    dx, dy, r = best_t
    c, s = np.cos(r), np.sin(r)
    ax = cx + c * (x - cx) - s * (y - cy) + dx
    ay = cy + s * (x - cx) + c * (y - cy) + dy
    # the transform as a pose of the SLAM map in the true map's frame (rotation about the origin, then shift)
    tx = cx - (c * cx - s * cy) + dx
    ty = cy - (s * cx + c * cy) + dy
    return _agreement(ax, ay, true_map, tolerance), (float(tx), float(ty), float(r))


def _agreement(x, y, true_map, tolerance):
    ti, tj = true_map.world_to_cell(x, y)
    inside = true_map.contains(ti, tj)
    slam_on_true = np.zeros(true_map.data.shape, dtype=bool)
    slam_on_true[tj[inside], ti[inside]] = True
    box = np.ones((2 * tolerance + 1, 2 * tolerance + 1), dtype=bool)
    walls = visible_walls(true_map)
    found = ndimage.binary_dilation(slam_on_true, structure=box)[walls]
    near_true = ndimage.binary_dilation(true_map.occupied, structure=box)
    precise = np.zeros(len(ti), dtype=bool)
    precise[inside] = near_true[tj[inside], ti[inside]]
    return WallAgreement(float(found.mean()) if found.size else np.nan,
                         float(precise.mean()) if precise.size else np.nan, int(walls.sum()), int(len(ti)))
