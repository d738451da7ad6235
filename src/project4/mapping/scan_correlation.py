"""Correlation of scan endpoints with the map, and GMapping's local search around a sampled pose.

The map enters through a capped distance field: d(x) = distance [m] from x to the mean hit point of
the nearest wall cell, capped at `cap` (GMapping searches a kernel of cells around each endpoint for the
nearest wall and measures to its mean hit point; the cap plays the role of its kernel size). The
nearest-wall lookup is kept in step with the grid by recomputing only the window a scan touched
(`DistanceField.refresh`); distances to mean hit points resolve poses finer than a cell.

Log likelihood of a pose: sum over the endpoints of -d^2 / (2 sigma^2) (sigma for the search, lsigma
for the particle weight); score: mean of exp(-d^2 / (2 sigma^2)), in [0, 1] (match quality).
The search (GMapping's ScanMatcher::optimize, hill climbing): from the sampled pose try a step of lstep
in +-x and +-y and astep in +-theta; take the best move if it raises the objective (log likelihood plus
the log motion prior), else halve the steps; stop after `iterations` halvings. All particles search
together, one numpy batch per round.
"""
import numpy as np
from scipy import ndimage


class DistanceField:
    """Capped distance [m] from a point to the mean hit point of its nearest wall cell in a LogOddsGrid.

    For every cell, `nearest` (H, W) holds the flat index of the nearest wall cell (log-odds > lo_wall)
    within reach of the cap, else -1 (from scipy's Euclidean distance transform, recomputed per touched
    window). Each cell also keeps a local wall line fitted through the hits of its 3 x 3 neighbourhood
    (mean point and normal, from the grid's hit moments). A point's distance is to that line when the
    hits are spread along one direction (a wall), else to the cell's mean hit point (a corner, a post),
    so it is measured to the surface, not to cell centres. Beyond `cap` [m] (or with no wall) it is cap.
    """

    def __init__(self, grid, cap, lo_wall=0.0):
        if not cap > 0:
            raise ValueError(f'distance cap must be > 0, got {cap!r}')
        self.grid = grid
        self.cap = float(cap)
        self.lo_wall = float(lo_wall)
        self.regrow()

    def regrow(self):
        """Recompute everything (after the grid grew)."""
        g = self.grid
        self.shape = g.shape
        self.origin = g.origin.copy()
        self.resolution = g.resolution
        self.nearest = np.full(self.shape, -1, dtype=np.int64)
        self.line = np.zeros((5,) + self.shape)         # per cell: mean x, mean y, normal x, normal y, is-a-line
        self._recompute((0, 0, self.shape[1], self.shape[0]))

    def refresh(self, window):
        """Update after the grid changed inside window (i0, j0, i1, j1) [cells, exclusive ends]."""
        g = self.grid
        if g.shape != self.shape or not np.array_equal(g.origin, self.origin):
            self.regrow()
        else:
            self._recompute(window)

    def _recompute(self, window):
        h, w = self.shape
        pad = int(np.ceil(self.cap / self.resolution)) + 1
        i0, j0, i1, j1 = window
        # cells whose nearest wall may change, and the walls that can be nearest to them
        ri0, rj0, ri1, rj1 = max(i0 - pad, 0), max(j0 - pad, 0), min(i1 + pad, w), min(j1 + pad, h)
        si0, sj0, si1, sj1 = max(ri0 - pad, 0), max(rj0 - pad, 0), min(ri1 + pad, w), min(rj1 + pad, h)
        if ri0 >= ri1 or rj0 >= rj1:
            return
        self._fit_lines(ri0, rj0, ri1, rj1)
        sub = self.grid.logodds[sj0:sj1, si0:si1] > self.lo_wall
        out = self.nearest[rj0:rj1, ri0:ri1]
        if not sub.any():
            out[:] = -1
            return
        d, (jj, ii) = ndimage.distance_transform_edt(~sub, return_indices=True)
        lin = (jj + sj0) * w + (ii + si0)
        lin[d * self.resolution > self.cap + self.resolution] = -1
        out[:] = lin[rj0 - sj0:rj1 - sj0, ri0 - si0:ri1 - si0]

    def _fit_lines(self, i0, j0, i1, j1):
        """Local wall line of every cell in the window: a fit through the hits of its 3 x 3 cells."""
        g = self.grid
        h, w = self.shape
        a0, b0, a1, b1 = max(i0 - 1, 0), max(j0 - 1, 0), min(i1 + 1, w), min(j1 + 1, h)
        sums = []
        for arr in (g.hits, g.hit_x, g.hit_y, g.hit_xx, g.hit_xy, g.hit_yy):
            padded = np.zeros((j1 - j0 + 2, i1 - i0 + 2))
            padded[b0 - j0 + 1:b1 - j0 + 1, a0 - i0 + 1:a1 - i0 + 1] = arr[b0:b1, a0:a1]
            box = sum(padded[dj:dj + j1 - j0, di:di + i1 - i0] for dj in range(3) for di in range(3))
            sums.append(box)
        n, sx, sy, sxx, sxy, syy = sums
        nn = np.maximum(n, 1.0)
        mx, my = sx / nn, sy / nn
        cxx = sxx / nn - mx * mx
        cxy = sxy / nn - mx * my
        cyy = syy / nn - my * my
        axis = 0.5 * np.arctan2(2.0 * cxy, cxx - cyy)              # direction of the largest spread
        spread = 0.5 * (cxx + cyy)
        dev = np.sqrt(0.25 * (cxx - cyy) ** 2 + cxy ** 2)
        lam_max, lam_min = spread + dev, spread - dev
        is_line = (n >= 3) & (lam_min < 0.1 * lam_max)
        own = g.hits[j0:j1, i0:i1] > 0
        self.line[:, j0:j1, i0:i1] = np.stack([
            np.where(own, g.hit_x[j0:j1, i0:i1] / np.maximum(g.hits[j0:j1, i0:i1], 1), mx),
            np.where(own, g.hit_y[j0:j1, i0:i1] / np.maximum(g.hits[j0:j1, i0:i1], 1), my),
            -np.sin(axis), np.cos(axis), is_line])

    def distance(self, xy):
        """Capped distance [m] (...,) from points xy (..., 2) [m] to their nearest wall's mean hit point."""
        xy = np.asarray(xy, dtype=float)
        h, w = self.shape
        i = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        inside = (i >= 0) & (j >= 0) & (i < w) & (j < h)
        n = np.where(inside, self.nearest[np.where(inside, j, 0), np.where(inside, i, 0)], -1)
        found = n >= 0
        k = np.where(found, n, 0)
        mx, my, nx, ny, is_line = (self.line[c].reshape(-1)[k] for c in range(5))
        dx = xy[..., 0] - mx
        dy = xy[..., 1] - my
        d = np.where(is_line > 0, np.abs(nx * dx + ny * dy), np.sqrt(dx * dx + dy * dy))
        return np.where(found, np.minimum(d, self.cap), self.cap)


def endpoints_in_world(poses, points):
    """Endpoints (B, 2) in the base frame seen from poses (M, 3) -> (M, B, 2) in the map frame."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    x = poses[:, 0:1] + c * points[None, :, 0] - s * points[None, :, 1]
    y = poses[:, 1:2] + s * points[None, :, 0] + c * points[None, :, 1]
    return np.stack([x, y], axis=-1)


def score(field, poses, points, sigma):
    """Match score (M,) in [0, 1] of poses (M, 3) for endpoints (B, 2) in the base frame."""
    d = field.distance(endpoints_in_world(poses, points))
    return np.exp(-0.5 * (d / sigma) ** 2).mean(axis=1)


def log_likelihood(field, poses, points, lsigma):
    """Log likelihood (M,) of endpoints (B, 2) from poses (M, 3): sum of -d^2 / (2 lsigma^2)."""
    d = field.distance(endpoints_in_world(poses, points))
    return -0.5 * ((d / lsigma) ** 2).sum(axis=1)


def log_motion_prior(poses, predicted, std):
    """Log density (M,) (up to a constant) of poses (M, 3) under a Gaussian around predicted (M, 3).

    std (M, 3): standard deviations of (forward, lateral, theta) in each predicted pose's frame [m, m, rad].
    """
    c = np.cos(predicted[:, 2])
    s = np.sin(predicted[:, 2])
    dx = poses[:, 0] - predicted[:, 0]
    dy = poses[:, 1] - predicted[:, 1]
    fwd = c * dx + s * dy
    lat = -s * dx + c * dy
    dth = (poses[:, 2] - predicted[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return -0.5 * ((fwd / std[:, 0]) ** 2 + (lat / std[:, 1]) ** 2 + (dth / std[:, 2]) ** 2)


_MOVES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)


def hill_climb(field, poses, points, sigma, lstep, astep, iterations, predicted=None, std=None, max_rounds=None):
    """GMapping's local search from each of poses (N, 3): returns (matched poses (N, 3), objective (N,)).

    The objective of a pose is the endpoints' log likelihood with std sigma (sum of -d^2 / (2 sigma^2))
    plus, when `predicted` (N, 3) and `std` (N, 3) are given, the log motion prior around the odometry
    prediction (GMapping's improved proposal, p(z | x, m) p(x | x', u), searched for its mode): where the
    scan does not constrain the pose (along a corridor) the odometry does. Each round tries the 6 moves
    (+-lstep in x, y; +-astep in theta) for every still-active pose and keeps the best if it raises the
    objective, else halves that pose's steps; a pose stops after `iterations` halvings (or after
    max_rounds rounds, default 8 * (iterations + 1)).
    """
    cur = np.array(poses, dtype=float).reshape(-1, 3)
    n = cur.shape[0]

    def objective(p, rows):
        value = log_likelihood(field, p, points, sigma)
        if predicted is not None:
            value = value + log_motion_prior(p, predicted[rows], std[rows])
        return value

    best = objective(cur, np.arange(n))
    if points.shape[0] == 0:
        return cur, best
    steps = np.tile(np.array([lstep, lstep, astep], dtype=float), (n, 1))
    halvings = np.zeros(n, dtype=np.int64)
    active = np.ones(n, dtype=bool)
    rounds = max_rounds if max_rounds is not None else 8 * (iterations + 1)
    for _ in range(rounds):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        cand = cur[idx, None, :] + _MOVES[None, :, :] * steps[idx, None, :]          # (n, 6, 3)
        sc = objective(cand.reshape(-1, 3), np.repeat(idx, 6)).reshape(idx.size, 6)
        k = np.argmax(sc, axis=1)
        top = sc[np.arange(idx.size), k]
        better = top > best[idx]
        moved = idx[better]
        cur[moved] = cand[better, k[better]]
        best[moved] = top[better]
        stuck = idx[~better]
        steps[stuck] *= 0.5
        halvings[stuck] += 1
        active[stuck[halvings[stuck] > iterations]] = False
    cur[:, 2] = (cur[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return cur, best
