"""Scan points, the reference (keyframe) scan with its fitted lines, and nearest-line correspondences.

The reference scan is prepared once per keyframe: each valid point gets the line fitted (principal
axis) through a window of its neighbours along the scan (fit_lines: the longest clean one of nine
windows, so corners stay sharp), is replaced by its projection onto that line (which averages the range
noise away) and carries the line's unit normal. Well-fitted normals matter: a wall's normal tilted by
noise gives spurious information along the wall, which in a corridor is the only weak direction.
Each ICP iteration pairs every reading with the nearest reference point: among the few keyframe beams
around its projected bearing (the keyframe is ordered by angle), or from a k-d tree. The point-to-line
residual of a reading p paired with reference point q of normal n is n . (p - q) (Censi, ICRA 2008,
with the line from a local fit instead of the two nearest points, which at 1 cm range noise and 4 mm
beam spacing would be mostly noise).
"""
import functools
from typing import NamedTuple, Optional

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from scipy.spatial import cKDTree

from project4.laser_scan import LaserScan


def scan_points(scan: LaserScan):
    """Valid readings of a LaserScan as points (M, 2) [m] in the laser frame, in beam order.

    A reading is valid if finite and range_min <= r < range_max (a reading at range_max is "no return").
    Returns (points (M, 2), beam indices (M,) int).
    """
    ranges = scan.ranges
    if scan.evenly_spaced:     # the bearings' unit vectors are the same for every scan of the sensor
        with np.errstate(invalid='ignore'):
            valid = np.isfinite(ranges) & (ranges >= scan.range_min) & (ranges < scan.range_max)
        idx = np.flatnonzero(valid)
        unit = _directions(float(scan.angle_min), float(scan.angle_increment), ranges.size)
        return unit[idx] * ranges[idx, None], idx
    angles = scan.angles
    with np.errstate(invalid='ignore'):
        valid = np.isfinite(ranges) & np.isfinite(angles) & (ranges >= scan.range_min) & (ranges < scan.range_max)
    idx = np.flatnonzero(valid)
    r, a = ranges[idx], angles[idx]
    return np.column_stack([r * np.cos(a), r * np.sin(a)]), idx


@functools.lru_cache(maxsize=8)
def _directions(angle_min, angle_increment, n):
    """(n, 2) read-only unit vectors (cos, sin) of the bearings angle_min + i angle_increment [rad]."""
    a = angle_min + angle_increment * np.arange(n)
    out = np.column_stack([np.cos(a), np.sin(a)])
    out.flags.writeable = False
    return out


class LazyTree:
    """A k-d tree (scipy cKDTree) over points (M, 2), built at its first query: the projection search
    rarely needs it."""
    __slots__ = ('points', '_tree')

    def __init__(self, points):
        self.points = points
        self._tree = None

    def query(self, *args, **kwargs):
        """cKDTree.query."""
        if self._tree is None:
            self._tree = cKDTree(self.points)
        return self._tree.query(*args, **kwargs)


FAR = 1e9  # [m] coordinate of the padding "points" of the beam-indexed table (never within reach)


class Reference(NamedTuple):
    """A keyframe prepared for matching.

    points (M, 2) [m] on their fitted lines, normals (M, 2) unit, weights (M,) in [0, 1] (line quality),
    tree: a k-d tree over the points (a LazyTree, built at its first query; None when M = 0).
    For the projection search (scans with evenly spaced beams): by_beam (2, B + 2 * pad) x, y of the point of
    each beam (FAR where the beam has none), beam_to_point (B + 2 * pad,) its row in `points` (-1: none),
    angle0 [rad] the angle of table row `pad`, increment [rad] (None: not evenly spaced), pad rows;
    windows (2 K, B) float32, K = 2 pad + 1: column b holds the x (rows 0 .. K-1) and then the y (rows K ..
    2K-1) of by_beam's columns b .. b + 2 pad, the search window of a point projected to beam b.
    packed (5, M): rows x, y, normal x, normal y, weight (what a point-to-line iteration gathers per pair).
    """
    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    tree: Optional[cKDTree]
    by_beam: Optional[np.ndarray] = None
    beam_to_point: Optional[np.ndarray] = None
    angle0: float = 0.0
    increment: Optional[float] = None
    pad: int = 0
    windows: Optional[np.ndarray] = None
    packed: Optional[np.ndarray] = None


def _window_stats(prefix, lo, hi):
    """Count, mean x, mean y and covariance terms xx, xy, yy of the points lo..hi-1 (hi exclusive; index
    arrays of any one shape) from prefix sums (5, M + 1) of x, y, xx, xy, yy."""
    cnt = (hi - lo).astype(float)
    sx, sy, sxx, sxy, syy = (prefix[k][hi] - prefix[k][lo] for k in range(5))   # (row-wise: the fast gather)
    inv = 1.0 / np.maximum(cnt, 1.0)
    mx, my = sx * inv, sy * inv
    cxx = np.maximum(sxx * inv - mx * mx, 0.0)
    cyy = np.maximum(syy * inv - my * my, 0.0)
    cxy = sxy * inv - mx * my
    return cnt, mx, my, cxx, cxy, cyy


def fit_lines(points, increment, fit_length=0.4, max_gap=0.25, sigma=0.01, min_points=5):
    """Local line through each point of an ordered scan: (projected points (M, 2), normals (M, 2), weights (M,)).

    points (M, 2): valid readings in beam order; increment [rad]: beam spacing (sets how many beams span
    a length at a given range). For each point, nine windows along the scan are tried: lengths
    fit_length, fit_length / 2, fit_length / 4 [m], centred on the point or ending at it on either side,
    none crossing a gap larger than max_gap [m] between consecutive points. The longest window whose
    spread across its principal axis is within 2 sigma^2 and that passes within 3 sigma of the point
    itself (a clean line at range noise sigma [m], through this point) is kept, so a point next to a
    corner takes the window on its own side. With no clean window the tightest is
    kept and the weight drops as 1 / (1 + excess spread / sigma^2); fewer than min_points in every
    window: weight 0. Prefix sums make every window O(1): the whole fit is O(M).
    """
    points = np.asarray(points, dtype=float)
    m = len(points)
    if m == 0:
        return points.copy(), np.zeros((0, 2)), np.zeros(0)
    x, y = points[:, 0], points[:, 1]
    # prefix sums (5, M + 1) of x, y, xx, xy, yy: any window's moments in O(1)
    prefix = np.zeros((5, m + 1))
    np.cumsum(np.stack([x, y, x * x, x * y, y * y]), axis=1, out=prefix[:, 1:])
    gap = np.hypot(np.diff(x), np.diff(y)) > max_gap
    seg = np.concatenate([[0], np.cumsum(gap)])
    seg_start = np.flatnonzero(np.concatenate([[True], gap]))
    seg_end = np.concatenate([seg_start[1:], [m]])
    lo_bound, hi_bound = seg_start[seg], seg_end[seg]           # this point's segment [lo, hi)
    idx = np.arange(m)
    spacing = np.maximum(np.hypot(x, y) * abs(increment), 1e-4)  # [m] between beams at this range
    # the nine windows (rows, in order of preference on ties): lengths fit_length, /2, /4, each centred,
    # ending at the point, starting at it
    n = np.maximum(np.ceil(np.array([[fit_length], [0.5 * fit_length], [0.25 * fit_length]]) / spacing)
                   .astype(np.intp), 2)                         # (3, M) beams per length
    half = n // 2
    lo = np.stack([idx - half, idx - n, np.broadcast_to(idx, n.shape)], axis=1).reshape(9, m)
    hi = np.stack([idx + half + 1, np.broadcast_to(idx + 1, n.shape), idx + n + 1], axis=1).reshape(9, m)
    lo = np.maximum(lo, lo_bound)
    hi = np.minimum(hi, hi_bound)
    cnt, mx, my, cxx, cxy, cyy = _window_stats(prefix, lo, hi)
    dxy = 0.5 * (cxx - cyy)
    root = np.sqrt(dxy * dxy + cxy * cxy)
    lam_small = np.maximum(0.5 * (cxx + cyy) - root, 0.0)
    # the point itself must lie on the line (else the window is mostly another surface): its distance from
    # the principal axis at angle ta = atan2(2 cxy, cxx - cyy) / 2, cos and sin of ta by the half-angle formulas
    with np.errstate(invalid='ignore', divide='ignore'):
        cos2 = np.where(root > 0.0, dxy / root, 1.0)
    cos_t = np.sqrt(np.maximum(0.5 * (1.0 + cos2), 0.0))
    sin_t = np.copysign(np.sqrt(np.maximum(0.5 * (1.0 - cos2), 0.0)), cxy)
    own = np.abs((y - my) * cos_t - (x - mx) * sin_t)
    enough = cnt >= min_points
    clean = enough & (lam_small <= 2.0 * sigma ** 2) & (own <= 3.0 * sigma)
    # clean windows rank by count (more points, better normal); others by spread, after all clean
    score = np.where(clean, -cnt, np.where(enough, lam_small, np.inf))
    pick = np.argmin(score, axis=0)                             # the first of equal scores, as in order
    cols = (pick, idx)
    best_score = score[cols]
    mx, my, cxx, cxy, cyy, lam_small = mx[cols], my[cols], cxx[cols], cxy[cols], cyy[cols], lam_small[cols]
    tangent_angle = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)
    normals = np.column_stack([-np.sin(tangent_angle), np.cos(tangent_angle)])
    excess = np.maximum(lam_small - sigma ** 2, 0.0)
    weights = np.where(best_score < np.inf, 1.0 / (1.0 + excess / sigma ** 2), 0.0)
    offset = (x - mx) * normals[:, 0] + (y - my) * normals[:, 1]
    projected = points - normals * offset[:, None]
    return projected, normals, weights


def build_reference(points, beams, angles, fit_length=0.4, max_gap=0.25, sigma=0.01, window=6):
    """Reference for matching from the ordered valid points (M, 2) of a keyframe scan (its own frame).

    beams (M,) int: the points' beam indices; angles (B,) [rad]: all beam angles of the scan. Evenly
    spaced angles enable the projection search (window: beams searched on each side; 0 = k-d tree only).
    fit_length, max_gap, sigma: see fit_lines.
    """
    angles = np.asarray(angles, dtype=float)
    steps = np.diff(angles)
    inc = float(steps.mean()) if len(angles) > 1 else 0.0
    projected, normals, weights = fit_lines(points, inc, fit_length, max_gap, sigma)
    keep = weights > 0.05
    projected, normals, weights = projected[keep], normals[keep], weights[keep]
    tree = LazyTree(projected) if len(projected) else None
    packed = np.concatenate([projected.T, normals.T, weights[None]])
    if len(angles) < 2 or window < 1:
        return Reference(projected, normals, weights, tree, packed=packed)
    if not (abs(inc) > 1e-9 and np.abs(steps - inc).max() <= 1e-6 + 1e-3 * abs(inc)):
        return Reference(projected, normals, weights, tree, packed=packed)
    n, pad = len(angles), int(window)
    table = np.full((2, n + 2 * pad), FAR)
    row = np.full(n + 2 * pad, -1, dtype=np.intp)
    kept_beams = np.asarray(beams)[keep] + pad
    table[:, kept_beams] = projected.T
    row[kept_beams] = np.arange(len(projected))
    if n * abs(inc) >= 2.0 * np.pi - 0.5 * abs(inc) and n > 2 * pad:
        # a full circle: the search window wraps across the seam
        table[:, :pad], table[:, n + pad:] = table[:, n:n + pad], table[:, pad:2 * pad]
        row[:pad], row[n + pad:] = row[n:n + pad], row[pad:2 * pad]
    return Reference(projected, normals, weights, tree, table, row, float(angles[0]), inc, pad,
                     window_table(table, pad), packed)


def window_table(by_beam, pad):
    """(2 K, B) float32 search windows (Reference.windows) of a beam table by_beam (2, B + 2 pad), K = 2 pad + 1."""
    k = 2 * pad + 1
    view = sliding_window_view(by_beam.astype(np.float32), k, axis=1)        # (2, B, K)
    return np.ascontiguousarray(view.transpose(0, 2, 1)).reshape(2 * k, -1)


def find_correspondences(reference, points, max_dist, projection=True):
    """Nearest reference point of each query point (N, 2) [m, reference frame] within max_dist [m].

    projection (and a reference with a beam table): search only the `pad` beams on each side of the
    beam whose bearing the point projects to (the keyframe is ordered by angle; Censi's trick; distances in
    float32, candidates within a relative 2^-19 (pad 6) of the nearest squared distance taken as tied, the
    first in beam order kept), else an exact k-d tree query. Returns (query indices (K,), reference indices
    (K,)) of the pairs found.
    """
    if reference.tree is None or len(points) == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty
    if projection and reference.increment is not None:
        pad, inc = reference.pad, reference.increment
        n = reference.by_beam.shape[1] - 2 * pad
        # angle from the first beam along the scan's direction, in [0, 2 pi), then cut at the middle of the
        # unscanned sector so that a bearing there goes to the nearer end (any angle_min, either direction)
        along = np.arctan2(points[:, 1], points[:, 0])
        along -= reference.angle0
        if inc < 0:
            np.negative(along, out=along)
        np.mod(along, 2.0 * np.pi, out=along)
        cut = 0.5 * ((n - 1) * abs(inc) + 2.0 * np.pi)
        along[along >= cut] -= 2.0 * np.pi
        np.divide(along, abs(inc), out=along)
        np.rint(along, out=along)
        # the beam b the point projects to (clipped to the scan); its window, table columns b .. b + 2 pad
        # (beams b - pad .. b + pad), is column b of the window table: one gather for every candidate's x and y,
        # squared distances in float32 (K, N)
        start = along.astype(np.intp)
        np.clip(start, 0, n - 1, out=start)
        windows = reference.windows
        if windows is None:
            windows = window_table(reference.by_beam, pad)
        k = 2 * pad + 1
        cand = windows.take(start, axis=1)
        p = points.T.astype(np.float32)
        d2, dy = cand[:k], cand[k:]
        d2 -= p[0]
        d2 *= d2
        dy -= p[1]
        dy *= dy
        d2 += dy
        # the nearest candidate and its offset in one integer minimum: non-negative floats order as their
        # bit patterns, and the low mantissa bits (a relative 2^-19 of d2 for pad 6) carry the offset
        bits = max(int(2 * pad).bit_length(), 1)
        low = np.int32((1 << bits) - 1)
        key = d2.view(np.int32)
        key &= ~low
        key |= np.arange(k, dtype=np.int32)[:, None]
        best = key.min(axis=0)
        offset = best & low
        best &= ~low
        found = np.flatnonzero(best.view(np.float32) <= np.float32(max_dist * max_dist))
        return found, reference.beam_to_point[start[found] + offset[found]]
    dist, j = reference.tree.query(points, k=1, distance_upper_bound=max_dist, workers=1)
    found = np.flatnonzero(np.isfinite(dist))
    return found, j[found]
