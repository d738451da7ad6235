"""Correlation of scan endpoints with the map, and GMapping's local search around a sampled pose.

The map enters through a capped distance field: d(x) = distance [m] from x to the mean hit point of
the nearest wall cell, capped at `cap` (GMapping searches a kernel of cells around each endpoint for the
nearest wall and measures to its mean hit point; the cap plays the role of its kernel size), measured
along the scan's own surface normal where the scan is locally straight (point to line, as PL-ICP), so
sparse hits on a far wall seen at a grazing angle do not pull a pose along the wall. The nearest-wall
lookup is kept in step with the grid by recomputing only the window a scan touched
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
    window), and `mean_xy` (H, W, 2) caches that wall cell's (range-weighted) mean hit point. A point's
    distance is to that mean point, or along the scan's normal there when one is given (point to line),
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
        self.mean_xy = np.zeros(self.shape + (2,))   # mean hit point of each cell's nearest wall [m]
        self.wall_normal = np.full(self.shape + (2,), np.nan)  # that wall's surface normal (NaN: not straight)
        self.wall_point = np.zeros(self.shape + (2,))  # a point of that wall's fitted line [m]
        self._recompute((0, 0, self.shape[1], self.shape[0]))

    def refresh(self, window):
        """Update after the grid changed inside window (i0, j0, i1, j1) [cells, exclusive ends] (and maybe grew)."""
        g = self.grid
        if g.shape != self.shape or not np.array_equal(g.origin, self.origin):
            if not self._grow():
                self.regrow()
                return
        self._recompute(window)

    def _grow(self):
        """After the grid grew by whole cells: move the cached fields into the new shape and recompute only the
        new cells within reach of the old area (the rest of the new area has no wall yet: the caller's window
        recomputes the walls just added). False when the grid changed otherwise (then regrow)."""
        g = self.grid
        shift = (self.origin - g.origin) / self.resolution
        di, dj = (int(v) for v in np.round(shift))
        h, w = self.shape
        nh, nw = g.shape
        if (g.resolution != self.resolution or not np.allclose(shift, (di, dj), atol=1e-6) or di < 0 or dj < 0
                or di + w > nw or dj + h > nh):
            return False
        old_nearest = self.nearest
        self.nearest = np.full((nh, nw), -1, dtype=np.int64)
        self.nearest[dj:dj + h, di:di + w] = np.where(old_nearest >= 0, (old_nearest // w + dj) * nw
                                                      + old_nearest % w + di, -1)
        for name, fill in (('mean_xy', 0.0), ('wall_normal', np.nan), ('wall_point', 0.0)):
            old = getattr(self, name)
            new = np.full((nh, nw, 2), fill)
            new[dj:dj + h, di:di + w] = old
            setattr(self, name, new)
        self.shape = g.shape
        self.origin = g.origin.copy()
        pad = int(np.ceil(self.cap / self.resolution)) + 1
        # bands of new cells along the old area's sides (each _recompute also pads its window by the cap)
        bands = ((di - pad, dj - pad, di, dj + h + pad), (di + w, dj - pad, di + w + pad, dj + h + pad),
                 (di, dj - pad, di + w, dj), (di, dj + h, di + w, dj + h + pad))
        for i0, j0, i1, j1 in bands:
            i0, j0, i1, j1 = max(i0, 0), max(j0, 0), min(i1, nw), min(j1, nh)
            if i0 < i1 and j0 < j1:
                self._recompute((i0, j0, i1, j1))
        return True

    def _recompute(self, window):
        h, w = self.shape
        pad = int(np.ceil(self.cap / self.resolution)) + 1
        i0, j0, i1, j1 = window
        # cells whose nearest wall may change, and the walls that can be nearest to them
        ri0, rj0, ri1, rj1 = max(i0 - pad, 0), max(j0 - pad, 0), min(i1 + pad, w), min(j1 + pad, h)
        # (the walls' normals need their WALL_NORMAL_SIZE neighbourhood inside too)
        spad = pad + WALL_NORMAL_SIZE // 2
        si0, sj0, si1, sj1 = max(ri0 - spad, 0), max(rj0 - spad, 0), min(ri1 + spad, w), min(rj1 + spad, h)
        if ri0 >= ri1 or rj0 >= rj1:
            return
        sub = self.grid.logodds[sj0:sj1, si0:si1] > self.lo_wall
        out = self.nearest[rj0:rj1, ri0:ri1]
        if not sub.any():
            out[:] = -1
            return
        d, (jj, ii) = ndimage.distance_transform_edt(~sub, return_indices=True)
        lin = (jj + sj0) * w + (ii + si0)
        lin[d * self.resolution > self.cap + self.resolution] = -1
        out[:] = lin[rj0 - sj0:rj1 - sj0, ri0 - si0:ri1 - si0]
        # the hit means of the window's walls changed too: cache each cell's nearest mean point
        g = self.grid
        k = np.maximum(out, 0)
        wsum = np.maximum(g.hit_w.reshape(-1)[k], 1e-12)
        self.mean_xy[rj0:rj1, ri0:ri1, 0] = g.hit_x.reshape(-1)[k] / wsum
        self.mean_xy[rj0:rj1, ri0:ri1, 1] = g.hit_y.reshape(-1)[k] / wsum
        # each wall cell's normal: the least-spread direction of the mean hit points of the walls around it
        nrm, ctr = wall_normals(sub, g.hit_x[sj0:sj1, si0:si1], g.hit_y[sj0:sj1, si0:si1], g.hit_w[sj0:sj1, si0:si1])
        lj = np.clip(jj[rj0 - sj0:rj1 - sj0, ri0 - si0:ri1 - si0], 0, sj1 - sj0 - 1)
        li = np.clip(ii[rj0 - sj0:rj1 - sj0, ri0 - si0:ri1 - si0], 0, si1 - si0 - 1)
        self.wall_normal[rj0:rj1, ri0:ri1] = nrm[lj, li]
        self.wall_point[rj0:rj1, ri0:ri1] = ctr[lj, li]

    def _nearest_cell(self, xy):
        """(flat index (...,) of the cell under xy (..., 2) [m], 0 outside; found (...,): a wall cell is near)."""
        xy = np.asarray(xy, dtype=float)
        h, w = self.shape
        i = np.floor((xy[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        j = np.floor((xy[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        inside = (i >= 0) & (j >= 0) & (i < w) & (j < h)
        lin = np.where(inside, j * w + i, 0)
        return lin, inside & (self.nearest.reshape(-1)[lin] >= 0)

    def nearest_normals(self, xy):
        """(unit normal (..., 2), line point (..., 2) [m]) of the line fitted to the walls around the nearest wall
        cell of points xy (..., 2) [m] (map frame); the normal is NaN where that wall is not locally straight,
        or there is none within the cap."""
        lin, found = self._nearest_cell(xy)
        return (np.where(found[..., None], self.wall_normal.reshape(-1, 2)[lin], np.nan),
                self.wall_point.reshape(-1, 2)[lin])

    def nearest_points(self, xy):
        """(mean hit point (..., 2) [m] of the nearest wall cell, found (...,) bool) for points xy (..., 2) [m]."""
        lin, found = self._nearest_cell(xy)
        return self.mean_xy.reshape(-1, 2)[lin], found

    def distance(self, xy, normals=None):
        """Capped distance [m] (...,) from points xy (..., 2) [m] to their nearest wall's mean hit point.

        normals (..., 2): the scan's surface normal at each point (NaN where the scan is not locally
        straight); where finite, the distance is measured along it (point to line), so a point sliding
        along a wall costs nothing, however sparse the wall's hits are.
        """
        m, found = self.nearest_points(xy)
        dx = xy[..., 0] - m[..., 0]
        dy = xy[..., 1] - m[..., 1]
        if normals is None:
            d = np.sqrt(dx * dx + dy * dy)
        else:
            along = np.abs(normals[..., 0] * dx + normals[..., 1] * dy)
            d = np.where(np.isnan(along), np.sqrt(dx * dx + dy * dy), along)
        return np.where(found, np.minimum(d, self.cap), self.cap)


WALL_NORMAL_SIZE = 5          # [cells] side of the neighbourhood whose mean hit points give a wall's normal
WALL_NORMAL_FLATNESS = 0.1    # a neighbourhood is straight when its small spread is below this fraction of its large


def wall_normals(wall, hit_x, hit_y, hit_w):
    """(normals (H, W, 2), line points (H, W, 2) [m]) of the wall cells wall (H, W) bool, from the grid's hit sums.

    The mean hit points of the wall cells in a WALL_NORMAL_SIZE square around each wall cell are fitted
    with a line (principal axis of their spread): its normal is the cell's normal, if the spread across is
    at most WALL_NORMAL_FLATNESS of the spread along (else, a corner or clutter, NaN); the line passes
    through their centroid (the line point). Averaged over every scan that hit those cells, such lines are
    far less noisy than one noisy scan's, and they do not step where range noise spreads a wall's hits over
    two rows of cells (each row's own mean lies off the surface by about the noise).
    """
    has = wall & (hit_w > 0)
    wsum = np.where(has, hit_w, 1.0)
    mx = np.where(has, hit_x / wsum, 0.0)
    my = np.where(has, hit_y / wsum, 0.0)
    ox, oy = (float(mx[has].mean()), float(my[has].mean())) if has.any() else (0.0, 0.0)
    mx = np.where(has, mx - ox, 0.0)
    my = np.where(has, my - oy, 0.0)
    box = lambda a: ndimage.uniform_filter(a, size=WALL_NORMAL_SIZE, mode='constant')  # noqa: E731
    n = box(has.astype(float))
    safe = np.maximum(n, 1e-12)
    ex, ey = box(mx) / safe, box(my) / safe
    cxx = box(mx * mx) / safe - ex * ex
    cyy = box(my * my) / safe - ey * ey
    cxy = box(mx * my) / safe - ex * ey
    half = 0.5 * (cxx - cyy)
    root = np.sqrt(half * half + cxy * cxy)
    mid = 0.5 * (cxx + cyy)
    flat = (mid - root) <= WALL_NORMAL_FLATNESS * (mid + root)
    along = 0.5 * np.arctan2(2 * cxy, cxx - cyy)               # direction of the large spread
    ok = has & flat & (n * WALL_NORMAL_SIZE ** 2 > 2.5)          # at least 3 wall cells
    out = np.stack([-np.sin(along), np.cos(along)], axis=-1)
    out[~ok] = np.nan
    return out, np.stack([ex + ox, ey + oy], axis=-1)


def scan_normals(points, max_gap=0.3, max_offset=0.02, k=1):
    """Unit surface normals (B, 2) of consecutive scan endpoints (B, 2) (in beam order), NaN at corners.

    The normal at point i is perpendicular to the chord from point i - k to point i + k; it is NaN when
    that chord is longer than max_gap [m] (a depth jump) or point i lies more than max_offset [m] off it.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    b = points.shape[0]
    normals = np.full((b, 2), np.nan)
    if b < 2 * k + 1:
        return normals
    prev, mid, nxt = points[:-2 * k], points[k:-k], points[2 * k:]
    chord = nxt - prev
    length = np.hypot(chord[:, 0], chord[:, 1])
    ok = (length > 1e-6) & (length < max_gap)
    nrm = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / np.maximum(length, 1e-9)[:, None]
    offset = np.abs(((mid - prev) * nrm).sum(axis=1))
    ok &= offset < max_offset
    normals[k:-k] = np.where(ok[:, None], nrm, np.nan)
    return normals


def endpoints_in_world(poses, points):
    """Endpoints (B, 2) in the base frame seen from poses (M, 3) -> (M, B, 2) in the map frame."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    x = poses[:, 0:1] + c * points[None, :, 0] - s * points[None, :, 1]
    y = poses[:, 1:2] + s * points[None, :, 0] + c * points[None, :, 1]
    return np.stack([x, y], axis=-1)


def normal_space_sample(normals, count, bins=8):
    """Indices of about `count` points chosen evenly across surface directions (normal-space sampling).

    normals (B, 2), NaN for points without a normal (one more bin). Each of the bins of normal direction
    (mod pi) gets an equal quota, taken evenly spaced in beam order within the bin, so the few points
    on surfaces across a corridor (which fix the position along it) are kept while the many points on
    its side walls are thinned (Rusinkiewicz and Levoy, Efficient variants of the ICP algorithm, 2001).
    """
    normals = np.asarray(normals, dtype=float).reshape(-1, 2)
    b = normals.shape[0]
    if b == 0 or count >= b:
        return np.arange(b)
    angle = np.arctan2(normals[:, 1], normals[:, 0]) % np.pi
    angle = np.nan_to_num(angle, nan=-1.0)
    bin_of = np.where(angle < 0, bins, np.minimum((angle / np.pi * bins).astype(np.int64), bins - 1))
    order = np.argsort(bin_of, kind='stable')
    sizes = np.bincount(bin_of, minlength=bins + 1)
    starts = np.cumsum(sizes) - sizes
    rank = np.arange(b) - starts[bin_of[order]]
    quota = max(1, int(np.ceil(count / max(np.count_nonzero(sizes), 1))))
    stride = np.maximum(np.ceil(sizes / quota), 1).astype(np.int64)
    keep = order[rank % stride[bin_of[order]] == 0]
    return np.sort(keep)


def rotate_normals(poses, normals):
    """Normals (B, 2) in the base frame seen from poses (M, 3) -> (M, B, 2) in the map frame (None stays None)."""
    if normals is None:
        return None
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    c = np.cos(poses[:, 2])[:, None]
    s = np.sin(poses[:, 2])[:, None]
    return np.stack([c * normals[None, :, 0] - s * normals[None, :, 1],
                     s * normals[None, :, 0] + c * normals[None, :, 1]], axis=-1)


def _distances(field, poses, points, normals):
    return field.distance(endpoints_in_world(poses, points), rotate_normals(poses, normals))


def score(field, poses, points, sigma, normals=None):
    """Match score (M,) in [0, 1] of poses (M, 3) for endpoints (B, 2) (normals (B, 2)) in the base frame."""
    d = _distances(field, poses, points, normals)
    return np.exp(-0.5 * (d / sigma) ** 2).mean(axis=1)


def log_likelihood(field, poses, points, lsigma, normals=None):
    """Log likelihood (M,) of endpoints (B, 2) from poses (M, 3): sum of -d^2 / (2 lsigma^2)."""
    d = _distances(field, poses, points, normals)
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


def hill_climb(field, poses, points, sigma, lstep, astep, iterations, predicted=None, std=None, normals=None,
               max_rounds=None):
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
        value = log_likelihood(field, p, points, sigma, normals)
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


def gauss_newton(field, poses, points, sigma, normals=None, predicted=None, std=None, iterations=2, huber=None,
                 tol=1e-4, map_normals=False):
    """Refine poses (N, 3) by Gauss-Newton steps on the point-to-line residuals (plus the motion prior).

    Residual of endpoint b: r_b = n_b . (p_b - m_b), n_b the scan normal in the map frame (or the unit
    vector from m_b to p_b where the scan has none), m_b the nearest wall's mean hit point; endpoints
    farther than the cap from any wall are left out. With `predicted` and `std`, the prior residuals
    (forward, lateral, theta offsets from the prediction, divided by std) join the system. One 3 x 3
    solve per pose and step, all poses at once. huber [m]: residuals beyond it are down-weighted by
    huber / |r| (iteratively reweighted least squares, so a few endpoints on unmapped or moved surfaces
    do not drag a pose fitted with a small sigma). map_normals: use the map's wall normals
    (DistanceField.nearest_normals, averaged over many scans) where the wall is straight, before the scan's. The steps stop early once no pose moves more than
    tol (translation [m], rotation [rad]). Returns the refined poses (N, 3).
    """
    cur = np.array(poses, dtype=float).reshape(-1, 3)
    if points.shape[0] == 0:
        return cur
    nw_base = normals
    for _ in range(iterations):
        wp = endpoints_in_world(cur, points)                      # (N, B, 2)
        m, found = field.nearest_points(wp)
        diff = wp - m
        dist = np.hypot(diff[..., 0], diff[..., 1])
        radial = diff / np.maximum(dist, 1e-9)[..., None]
        if nw_base is not None:
            nw = rotate_normals(cur, nw_base)
            nw = np.where(np.isnan(nw), radial, nw)
        else:
            nw = radial
        if map_normals:
            mn, mp = field.nearest_normals(wp)
            line = ~np.isnan(mn[..., 0])
            nw = np.where(line[..., None], mn, nw)
            diff = np.where(line[..., None], wp - mp, diff)
        r = (nw * diff).sum(axis=-1)
        inlier = (found & (dist < field.cap)).astype(float)
        if huber is not None:
            inlier = inlier * np.minimum(1.0, huber / np.maximum(np.abs(r), 1e-12))
        ox = wp[..., 0] - cur[:, 0:1]
        oy = wp[..., 1] - cur[:, 1:2]
        jac = np.stack([nw[..., 0], nw[..., 1], -nw[..., 0] * oy + nw[..., 1] * ox], axis=-1)
        wjac = jac * inlier[..., None]
        hess = np.einsum('nbi,nbj->nij', wjac, jac) / sigma ** 2
        grad = np.einsum('nbi,nb->ni', wjac, r) / sigma ** 2
        if predicted is not None:
            c = np.cos(predicted[:, 2])
            s = np.sin(predicted[:, 2])
            dx = cur[:, 0] - predicted[:, 0]
            dy = cur[:, 1] - predicted[:, 1]
            e = np.stack([c * dx + s * dy, -s * dx + c * dy,
                          (cur[:, 2] - predicted[:, 2] + np.pi) % (2 * np.pi) - np.pi], axis=1)
            jp = np.zeros((cur.shape[0], 3, 3))
            jp[:, 0, 0], jp[:, 0, 1], jp[:, 1, 0], jp[:, 1, 1], jp[:, 2, 2] = c, s, -s, c, 1.0
            wgt = 1.0 / std ** 2
            hess = hess + np.einsum('nki,nk,nkj->nij', jp, wgt, jp)
            grad = grad + np.einsum('nki,nk,nk->ni', jp, wgt, e)
        hess = hess + 1e-9 * np.eye(3)
        step = -np.linalg.solve(hess, grad[..., None])[..., 0]
        cur = cur + step
        if np.abs(step).max() < tol:
            break
    cur[:, 2] = (cur[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return cur


CORNER_RANGE = 4.0   # [m] endpoints closer than this count point to point where their wall fits no line


def match_information(field, poses, points, max_distance, length=1.0):
    """Information matrices (N, 3, 3) of the scan match at poses (N, 3), in effective correspondences.

    Sum over the endpoints (B, 2) (base frame) of J^T J, J the Jacobian of the endpoint's residual with
    respect to (x, y, theta * length), length [m] the yaw scale: where the nearest wall is straight
    (DistanceField.nearest_normals) the point-to-line residual n . (p - m), J = (n_x, n_y, (o x n) / length),
    n the wall normal, o the endpoint's offset from the pose [m]; where it is not (a corner, a box's edge)
    and the endpoint is closer than CORNER_RANGE to the pose, the point-to-point residual p - m to the
    nearest wall's mean hit point (two rows, x and y). Farther endpoints without a line are left out: they
    are mostly the sparse hits of a wall seen at a grazing angle, whose isolated cells fit no line and
    would pass for a constraint along a corridor that is not there. Endpoints farther than max_distance [m]
    from their wall do not count. An eigenvalue counts how many endpoints pin the pose along its
    eigenvector: along a corridor seen only as two straight side walls it is near zero.
    """
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    if points.shape[0] == 0:
        return np.zeros((poses.shape[0], 3, 3))
    wp = endpoints_in_world(poses, points)                          # (N, B, 2)
    mn, mp = field.nearest_normals(wp)
    mean, found = field.nearest_points(wp)
    line = ~np.isnan(mn[..., 0])
    n = np.where(line[..., None], mn, 0.0)
    on_line = line & (np.abs((n * (wp - mp)).sum(axis=-1)) < max_distance)
    d = wp - mean
    near = np.hypot(points[:, 0], points[:, 1]) < CORNER_RANGE
    at_point = found & ~line & near[None, :] & (np.hypot(d[..., 0], d[..., 1]) < max_distance)
    ox = (wp[..., 0] - poses[:, 0:1]) / length
    oy = (wp[..., 1] - poses[:, 1:2]) / length
    jl = np.stack([n[..., 0], n[..., 1], ox * n[..., 1] - oy * n[..., 0]], axis=-1) * on_line[..., None]
    info = np.einsum('nbi,nbj->nij', jl, jl)
    w = at_point.astype(float)                                      # point to point: rows (1, 0, -oy), (0, 1, ox)
    info[:, 0, 0] += w.sum(axis=1)
    info[:, 1, 1] += w.sum(axis=1)
    info[:, 0, 2] += -(w * oy).sum(axis=1)
    info[:, 1, 2] += (w * ox).sum(axis=1)
    info[:, 2, 2] += (w * (ox * ox + oy * oy)).sum(axis=1)
    info[:, 2, 0] = info[:, 0, 2]
    info[:, 2, 1] = info[:, 1, 2]
    return info


def keep_constrained(matched, predicted, information, min_eigenvalue, length=1.0):
    """Matched poses (N, 3) with their correction from predicted (N, 3) kept only where the match constrains it.

    The correction c = matched - predicted (theta wrapped, scaled by length [m]) is split along the
    eigenvectors v_k of the match information (N, 3, 3) (match_information); the part along v_k is kept
    in the fraction lambda_k / (lambda_k + min_eigenvalue): a direction pinned by many endpoints takes the
    match, one no scan feature fixes (along a featureless corridor) keeps the odometry prediction, as if
    the odometry were worth min_eigenvalue correspondences (an information-weighted fusion of the two).
    """
    matched = np.asarray(matched, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    corr = matched - predicted
    corr[:, 2] = ((corr[:, 2] + np.pi) % (2 * np.pi) - np.pi) * length
    lam, vec = np.linalg.eigh(information)                          # (N, 3), (N, 3, 3) columns
    gain = np.maximum(lam, 0.0) / (np.maximum(lam, 0.0) + min_eigenvalue)
    along = np.einsum('nik,ni->nk', vec, corr)
    kept = np.einsum('nik,nk->ni', vec, along * gain)
    kept[:, 2] /= length
    out = predicted + kept
    out[:, 2] = (out[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return out


FLAT_SCORE = 1e-9   # [nats] candidate scores this close to the best tie


def _grid(half, step):
    n = int(np.floor(half / step + 1e-9))
    return np.arange(-n, n + 1) * step


def correlative_steps(field, points):
    """(translation step [m], yaw step [rad]) of correlative_search's first level for endpoints (B, 2) [m]: half
    the distance cap, and the yaw that moves the median endpoint by as much."""
    reach = max(float(np.median(np.hypot(points[:, 0], points[:, 1]))), 0.5) if points.shape[0] else 0.5
    return 0.5 * field.cap, 0.5 * field.cap / reach


def correlative_search(field, pose, points, sigma, angle_window, translation_window, normals=None, levels=2,
                       angle_step=None, translation_step=None):
    """Coarse-to-fine exhaustive search for the pose (3,) [m, m, rad] best matching endpoints (B, 2) near pose (3,).

    Level 1 scores (log_likelihood with std sigma) every pose of a grid in the pose's own frame: yaw offsets
    within +-angle_window [rad] at angle_step (default: the angle that moves the median endpoint by half the
    distance cap), translations within +-translation_window [m] at translation_step (default half the cap);
    each next level searches +-1 step of the last around its best at a quarter of the steps. For odometry
    steps far larger than hill climbing's basin (Olson, Real-time correlative scan matching, 2009, without
    the multi-resolution bound): one numpy batch per level. Among equal scores the smallest offset wins;
    where every pose scores the same (no endpoint near a wall) the result is `pose` itself.
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    if points.shape[0] == 0:
        return pose
    first_t, first_a = correlative_steps(field, points)
    ts = translation_step or first_t
    ast = angle_step or first_a
    best = np.zeros(3)
    aw, tw = float(angle_window), float(translation_window)
    limit = np.array([tw, tw, aw])
    for _ in range(levels):
        da, dt = _grid(aw, ast), _grid(tw, ts)
        ga, gx, gy = np.meshgrid(da, dt, dt, indexing='ij')
        cand = best + np.stack([gx.ravel(), gy.ravel(), ga.ravel()], axis=1)
        c, s = np.cos(pose[2]), np.sin(pose[2])
        poses = np.stack([pose[0] + c * cand[:, 0] - s * cand[:, 1], pose[1] + s * cand[:, 0] + c * cand[:, 1],
                          pose[2] + cand[:, 2]], axis=1)
        value = np.concatenate([log_likelihood(field, poses[i:i + 4096], points, sigma, normals)
                                for i in range(0, poses.shape[0], 4096)])
        tied = np.flatnonzero(value >= value.max() - FLAT_SCORE)
        if tied.size == value.size and np.allclose(best, 0.0):
            break                          # the map says nothing here: keep the prediction
        best = cand[tied[np.argmin(np.sum((cand[tied] / np.maximum(limit, 1e-9)) ** 2, axis=1))]]  # ties: nearest
        aw, tw, ast, ts = ast, ts, ast / 4, ts / 4
    c, s = np.cos(pose[2]), np.sin(pose[2])
    out = np.array([pose[0] + c * best[0] - s * best[1], pose[1] + s * best[0] + c * best[1], pose[2] + best[2]])
    out[2] = (out[2] + np.pi) % (2 * np.pi) - np.pi
    return out
