"""Scan points, the reference (keyframe) scan with its fitted lines, and nearest-line correspondences.

The reference scan is prepared once per keyframe: each valid point gets the line fitted (principal
axis) through its neighbours along the scan (`orientation_neighbourhood` beams, only neighbours closer
than `clustering_threshold`), is replaced by its projection onto that line (which averages the range
noise away) and carries the line's unit normal. A k-d tree over the reference points answers the
nearest-point queries of every ICP iteration. The point-to-line residual of a reading p paired with
reference point q of normal n is n . (p - q) (Censi, ICRA 2008, with the line from a local fit instead
of the two nearest points, which at 1 cm range noise and 4 mm beam spacing would be mostly noise).
"""
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree


class Scan(NamedTuple):
    """A planar laser scan in the library: ranges (N,) [m] (NaN/inf allowed), beam angles (N,) [rad]."""
    ranges: np.ndarray
    angles: np.ndarray
    range_min: float
    range_max: float


def scan_points(scan):
    """Valid readings of `scan` as points (M, 2) [m] in the scan frame, in beam order.

    A reading is valid if finite and range_min <= r < range_max (a reading at range_max is "no return").
    Returns (points (M, 2), beam indices (M,) int).
    """
    ranges = np.asarray(scan.ranges, dtype=float)
    angles = np.asarray(scan.angles, dtype=float)
    if ranges.shape != angles.shape or ranges.ndim != 1:
        raise ValueError(f'scan ranges {ranges.shape} and angles {angles.shape} must be equal 1-D shapes')
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(ranges) & np.isfinite(angles) & (ranges >= scan.range_min) & (ranges < scan.range_max)
    idx = np.flatnonzero(valid)
    r, a = ranges[idx], angles[idx]
    return np.column_stack([r * np.cos(a), r * np.sin(a)]), idx


class Reference(NamedTuple):
    """A keyframe prepared for matching: points on their fitted lines (M, 2), unit normals (M, 2),
    per-point weights (M,) in [0, 1] (line quality), and a k-d tree over the points."""
    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    tree: cKDTree


def fit_lines(points, neighbourhood=20, max_distance=0.25, sigma=0.01, min_neighbours=3):
    """Local line through each point of an ordered scan: (projected points (M, 2), normals (M, 2), weights (M,)).

    neighbourhood: number of neighbours (both sides together) along the scan order; those farther than
    max_distance [m] from the point are ignored. A point with fewer than `min_neighbours` usable
    neighbours gets weight 0 (it is not used as a reference); one whose neighbours spread across the line
    more than the range noise `sigma` [m] explains (a corner, clutter) gets a weight below 1.
    """
    points = np.asarray(points, dtype=float)
    m = len(points)
    half = max(1, int(neighbourhood) // 2)
    if m == 0:
        return points.copy(), np.zeros((0, 2)), np.zeros(0)
    offsets = np.arange(-half, half + 1)
    idx = np.arange(m)[:, None] + offsets[None, :]
    inside = (idx >= 0) & (idx < m)
    nb = points[np.clip(idx, 0, m - 1)]                       # (M, K, 2)
    d2 = np.sum((nb - points[:, None, :]) ** 2, axis=2)
    w = (inside & (d2 <= max_distance ** 2)).astype(float)   # includes the point itself
    count = w.sum(axis=1)
    mean = np.einsum('mk,mkd->md', w, nb) / count[:, None]
    dev = (nb - mean[:, None, :]) * w[:, :, None]
    cxx = np.einsum('mk,mk->m', dev[..., 0], dev[..., 0]) / count
    cyy = np.einsum('mk,mk->m', dev[..., 1], dev[..., 1]) / count
    cxy = np.einsum('mk,mk->m', dev[..., 0], dev[..., 1]) / count
    tangent_angle = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    normals = np.column_stack([-np.sin(tangent_angle), np.cos(tangent_angle)])
    half_sum = 0.5 * (cxx + cyy)
    root = np.sqrt((0.5 * (cxx - cyy)) ** 2 + cxy ** 2)
    lam_small = np.maximum(half_sum - root, 0.0)
    # line quality: 1 when the spread across the line is range noise, -> 0 as it exceeds it
    excess = np.maximum(lam_small - sigma ** 2, 0.0)
    weights = 1.0 / (1.0 + excess / sigma ** 2)
    weights[count < min_neighbours + 1] = 0.0
    projected = points - normals * np.sum((points - mean) * normals, axis=1)[:, None]
    return projected, normals, weights


def build_reference(points, neighbourhood=20, max_distance=0.25, sigma=0.01):
    """Reference for matching from the ordered valid points (M, 2) of a keyframe scan (its own frame)."""
    projected, normals, weights = fit_lines(points, neighbourhood, max_distance, sigma)
    keep = weights > 0.05
    projected, normals, weights = projected[keep], normals[keep], weights[keep]
    return Reference(projected, normals, weights, cKDTree(projected) if len(projected) else None)


def find_correspondences(reference, points, max_dist):
    """Nearest reference point of each query point (N, 2) within max_dist [m].

    Returns (query indices (K,), reference indices (K,)) of the pairs found.
    """
    if reference.tree is None or len(points) == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty
    dist, j = reference.tree.query(points, k=1, distance_upper_bound=max_dist, workers=1)
    found = np.flatnonzero(np.isfinite(dist))
    return found, j[found]
