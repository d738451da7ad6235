"""Wide scan-to-submap search by branch and bound over max-pooled likelihood grids, with an alias test.

For a loop closure whose pose-graph uncertainty is large (Killian's big loops come back 10 m and several degrees
off), the window to search is metres wide: too many poses to score one by one (a +-15 m, +-10 deg window at
0.1 m / 0.3 deg is ~25 million poses). As multi-resolution correlative scan matching does (Olson, Real-time
correlative scan matching, 2009; Cartographer's fast correlative scan matcher, Hess et al. 2016):

- the submap's hits are rasterized at `resolution` into a likelihood grid L = exp(-d^2 / (2 sigma^2)), d [m] the
  distance from a cell's centre to the nearest hit cell (Euclidean distance transform);
- level h of a pyramid holds M_h[j, i] = max of L over the 2^h x 2^h cells [j, j + 2^h) x [i, i + 2^h), so for a
  block of 2^h x 2^h whole-cell translations the mean over the scan points of M_h at each point's cell is an upper
  bound of the score of every pose in the block (the score of a pose: the mean of L at its points' cells);
- for every yaw of the window (steps that move the farthest point by about one cell) the scan points are rotated
  once; the blocks of the coarsest level cover the translation window; blocks whose bound cannot beat the best
  score found so far are pruned, the others split into 4 children, down to single cells (level 0, the exact
  score). The best score is primed at each level by a greedy descent from the best-bounded blocks, so pruning
  bites early. All blocks of a level are scored in one numpy batch (no loop per pose or per point).
- the alias test (as the brief of issue #5 asks: the best peak clearly above any peak farther than about 1 m):
  the same branch and bound again, leaving out the poses within alias_distance [m] of the best translation, finds
  the best score elsewhere in the window (pruned below a fraction of the best, which is then "clearly unique").
  A corridor that fits slid along itself, or a repeated structure, gives a runner-up about as good as the best.

The search is exact (the best pose of the discretized window), unless a level has more than max_nodes blocks
left: then only the best-bounded max_nodes are kept (flagged in the result).

Shapes: points (B, 2) [m] in the robot frame; hits (P, 2) [m] in the map frame; poses (3,) [m, m, rad].
"""
from typing import NamedTuple

import numpy as np
from scipy.ndimage import distance_transform_edt

MAX_LEVELS = 7            # coarsest level: blocks of 2^7 = 128 cells
GREEDY_STARTS = 4         # blocks descended greedily per level to prime the best score
MAX_NODES = 400_000       # blocks kept per level at most (the search stops being exact beyond)


class WideMatch(NamedTuple):
    """Result of wide_search: pose (3,) of the best discretized pose, its score (mean likelihood of the points, 0..1),
    runner_up: the best score farther than alias_distance from it (0 if below the pruning floor), runner_up_pose (3,)
    or None, exact: False if a level was truncated to max_nodes blocks, nodes: blocks scored in all."""
    pose: np.ndarray
    score: float
    runner_up: float
    runner_up_pose: object
    exact: bool
    nodes: int


class LikelihoodPyramid:
    """Max-pooled likelihood grids of a submap's hits (see the module docstring).

    hits (P, 2) [m] map frame; resolution [m]; sigma [m] of the likelihood; levels: the pyramid's top level h
    (blocks of 2^h cells). The grid is padded by 2^levels empty cells on every side, so a block starting up to
    that far outside still has its true maximum.
    """

    def __init__(self, hits, resolution, sigma, levels):
        hits = np.asarray(hits, dtype=float).reshape(-1, 2)
        if hits.shape[0] == 0:
            raise ValueError('LikelihoodPyramid needs at least one hit')
        if not (resolution > 0 and sigma > 0 and 0 <= levels <= 12):
            raise ValueError(f'bad pyramid parameters: resolution {resolution!r}, sigma {sigma!r}, levels {levels!r}')
        self.resolution = float(resolution)
        self.levels = int(levels)
        pad = 2 ** self.levels
        reach = int(np.ceil(3.0 * sigma / resolution)) + 1       # beyond 3 sigma the likelihood is ~0
        lo = np.floor(hits.min(axis=0) / resolution).astype(np.int64) - reach - pad
        hi = np.floor(hits.max(axis=0) / resolution).astype(np.int64) + reach + pad
        self.origin = lo * resolution                             # world (x, y) of cell (0, 0)'s corner
        w, h = int(hi[0] - lo[0] + 1), int(hi[1] - lo[1] + 1)
        ij = np.floor(hits / resolution).astype(np.int64) - lo
        occupied = np.zeros((h, w), dtype=bool)
        occupied[ij[:, 1], ij[:, 0]] = True
        d = distance_transform_edt(~occupied) * resolution
        likelihood = np.exp(-0.5 * (d / sigma) ** 2).astype(np.float32)
        self.grids = [likelihood]
        for level in range(1, self.levels + 1):
            half = 2 ** (level - 1)
            prev = self.grids[-1]
            m = prev.copy()
            m[:, :-half] = np.maximum(m[:, :-half], prev[:, half:])
            m2 = m.copy()
            m2[:-half, :] = np.maximum(m2[:-half, :], m[half:, :])
            self.grids.append(m2)
        self.shape = (h, w)

    def cells(self, xy):
        """Integer cells (..., 2) as (i, j) of world points xy (..., 2) [m]."""
        return np.floor((np.asarray(xy) - self.origin) / self.resolution).astype(np.int64)

    def lookup(self, level, cells):
        """Values (...) of level's grid at cells (..., 2) (i, j); 0 outside the grid."""
        h, w = self.shape
        i, j = cells[..., 0], cells[..., 1]
        inside = (i >= 0) & (i < w) & (j >= 0) & (j < h)
        v = self.grids[level][np.clip(j, 0, h - 1), np.clip(i, 0, w - 1)]
        return np.where(inside, v, 0.0)


def rotated_cells(pyramid, pose, points, yaws):
    """(A, B, 2) cells of the points (B, 2) at the pose's position with yaw pose[2] + yaws (A,)."""
    a = pose[2] + yaws
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    x = pose[0] + c * points[None, :, 0] - s * points[None, :, 1]
    y = pose[1] + s * points[None, :, 0] + c * points[None, :, 1]
    return pyramid.cells(np.stack([x, y], axis=-1))


def _bounds(pyramid, cells, nodes, level):
    """Bounds (N,) of blocks nodes (N, 3) = (yaw index, di, dj) at level: the mean of the level's grid at the points."""
    if nodes.shape[0] == 0:
        return np.zeros(0)
    out = np.empty(nodes.shape[0])
    chunk = max(1, 2_000_000 // max(cells.shape[1], 1))
    for s in range(0, nodes.shape[0], chunk):
        n = nodes[s:s + chunk]
        c = cells[n[:, 0]] + n[:, None, 1:3]
        out[s:s + chunk] = pyramid.lookup(level, c).mean(axis=1)
    return out


def _children(nodes, level):
    """The 4 sub-blocks (4N, 3) at level - 1 of blocks nodes (N, 3) at level."""
    half = 2 ** (level - 1)
    d = np.array([[0, 0, 0], [0, half, 0], [0, 0, half], [0, half, half]], dtype=np.int64)
    return (nodes[:, None, :] + d[None, :, :]).reshape(-1, 3)


def _outside(nodes, level, centre, radius_cells):
    """(N,) whether a block (N, 3) at level holds a translation farther than radius_cells from centre (2,) [cells];
    at level 0: whether its own translation is farther."""
    size = 2 ** level - 1
    lo = nodes[:, 1:3] - centre
    hi = lo + size
    far = np.maximum(np.abs(lo), np.abs(hi))                      # farthest corner, per axis
    return np.hypot(far[:, 0], far[:, 1]) > radius_cells


def _branch_and_bound(pyramid, cells, roots, floor, keep=None, max_nodes=MAX_NODES):
    """Best leaf (node (3,) or None, score) over the blocks below roots (N, 3) (pyramid top level) with a score
    above floor; keep(nodes, level) -> (N,) bool leaves out blocks (or leaves) wholly outside the allowed set."""
    best_node, best = None, float(floor)
    exact, scored = True, 0
    nodes, level = roots, pyramid.levels
    while nodes.shape[0] and level >= 0:
        if keep is not None:
            nodes = nodes[keep(nodes, level)]
        b = _bounds(pyramid, cells, nodes, level)
        scored += nodes.shape[0]
        if level == 0:
            if b.size and b.max() > best:
                k = int(np.argmax(b))
                best_node, best = nodes[k], float(b[k])
            break
        # prime the best score: greedy descent from the best-bounded blocks
        top = nodes[np.argsort(-b)[:GREEDY_STARTS]]
        for lv in range(level, 0, -1):
            ch = _children(top, lv)
            ok = keep(ch, lv - 1) if keep is not None else np.ones(ch.shape[0], bool)
            cb = np.where(ok, _bounds(pyramid, cells, ch, lv - 1), -np.inf).reshape(-1, 4)
            scored += ch.shape[0]
            top = ch.reshape(-1, 4, 3)[np.arange(top.shape[0]), np.argmax(cb, axis=1)]
            if lv - 1 == 0:
                leaf = cb.max(axis=1)
                if leaf.size and leaf.max() > best:
                    k = int(np.argmax(leaf))
                    best_node, best = top[k], float(leaf[k])
        alive = b > best
        nodes, b = nodes[alive], b[alive]
        if nodes.shape[0] * 4 > max_nodes:
            exact = False
            order = np.argsort(-b)[:max_nodes // 4]
            nodes = nodes[order]
        nodes = _children(nodes, level)
        level -= 1
    return best_node, best, exact, scored


def wide_search(hits, pose, points, translation_window, angle_window, resolution=0.1, sigma=0.1,
                alias_distance=1.0, alias_floor=0.5, max_nodes=MAX_NODES):
    """The best pose (WideMatch) of scan points (B, 2) against the submap hits (P, 2) within +-translation_window [m]
    (in x and y of the map frame) and +-angle_window [rad] around pose (3,), and the best score farther than
    alias_distance [m] from it (searched down to alias_floor times the best score; below that runner_up is 0).

    resolution [m]: the cell of the likelihood grid and the translation step; the yaw step moves the farthest
    point by one cell. sigma [m]: the likelihood's width.
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if points.shape[0] == 0:
        raise ValueError('wide_search needs at least one scan point')
    if not (translation_window >= 0 and angle_window >= 0):
        raise ValueError(f'windows must be >= 0, got {translation_window!r}, {angle_window!r}')
    n = int(np.ceil(translation_window / resolution))
    levels = int(np.clip(np.ceil(np.log2(2 * n + 1)) - 1, 0, MAX_LEVELS))
    pyramid = LikelihoodPyramid(hits, resolution, sigma, levels)
    reach = max(float(np.hypot(points[:, 0], points[:, 1]).max()), resolution)
    step = resolution / reach
    m = int(np.ceil(angle_window / step))
    yaws = np.arange(-m, m + 1) * step if m > 0 else np.zeros(1)
    cells = rotated_cells(pyramid, pose, points, yaws)
    size = 2 ** levels
    starts = np.arange(-n, n + 1, size)
    ga, gi, gj = np.meshgrid(np.arange(yaws.size), starts, starts, indexing='ij')
    roots = np.stack([ga.ravel(), gi.ravel(), gj.ravel()], axis=1).astype(np.int64)

    def inside(nodes, level):                                     # blocks starting beyond the window are dropped
        return (nodes[:, 1] <= n) & (nodes[:, 2] <= n)

    node, best, exact, scored = _branch_and_bound(pyramid, cells, roots, -1.0, inside, max_nodes)

    def to_pose(nd):
        return np.array([pose[0] + nd[1] * resolution, pose[1] + nd[2] * resolution,
                         (pose[2] + yaws[nd[0]] + np.pi) % (2 * np.pi) - np.pi])

    radius = alias_distance / resolution
    centre = node[1:3].astype(float)

    def elsewhere(nodes, level):
        return inside(nodes, level) & _outside(nodes, level, centre, radius)

    other, runner, exact2, scored2 = _branch_and_bound(pyramid, cells, roots, alias_floor * best, elsewhere, max_nodes)
    return WideMatch(to_pose(node), best, runner if other is not None else 0.0,
                     to_pose(other) if other is not None else None, exact and exact2, scored + scored2)
