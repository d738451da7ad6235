"""set_waypoints for an arbitrary circuit track, from the map alone.

Method (all on the course's rotated matrix, `RotatedMap`, i along x, j along y):

1. Obstacles are the occupied and unknown cells plus everything beyond the map; obstacle specks smaller than
   `speckle_area` (SLAM noise) are dropped. The clearance D (distance transform [m]) of the free space follows.
2. The drivable set is {D >= r}, r = min(min_clearance, 0.95 D(start)). The start must lie inside the map on a
   free cell with D >= min_start_clearance, else `WaypointError`.
3. Islands: the components of the non-drivable set other than the one holding the map border (the largest,
   and up to max_islands - 1 more of area >= island_area). None: `WaypointError`. From each island's deepest
   point a ray points away from the start.
4. A short bar (`start_bar`) across the start closes the way back, and Dijkstra (8-connected) runs from just
   ahead of the start to just behind it over the drivable cells x one bit per ray; an edge that crosses a ray
   flips its bit. A path that ends with every bit set crossed each ray an odd number of times: it goes around
   every island (a circuit, driven in the direction the car faces); if there is none, the cheapest one around
   the largest island. The cost per metre is (c_sat / min(D, c_sat))^2 with c_sat = waypoint_margin * res: a
   ridge-following of the clearance up to c_sat (the course's waypoint_margin, 24 px = 1.2 m), plain
   shortest path where the space is wider.
   No path: `WaypointError` (the room map ends here). Nor is a path that comes back within r of itself far along
   it (`_retrace`): that is a way out and back around a small island, left when a blocked or broken corridor joins
   the track's inside to the outside.
5. The loop is smoothed (smoothing.smooth_closed_path: an elastic band keeping `path_clearance` and
   `kappa_max`, so that a car-like planner can follow it), and waypoints are placed where the integral of
   1 / spacing + |kappa| / turn_step crosses an integer: every `spacing` metres on straights, every
   `turn_step` radians of heading change in curves. Waypoint 0 and the last are the start pose.
"""
from dataclasses import dataclass, replace

import cv2
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from project4.planning.map_rotation import RotatedMap
from project4.planning.polyline import closed_curvature, resample_closed
from project4.planning.smoothing import (KAPPA_LIMIT, KAPPA_MAX, PATH_CLEARANCE, ClearanceField, SmoothingConfig,
                                         bilinear, smooth_closed_path)


class WaypointError(RuntimeError):
    """No usable circuit through the start pose (the message says why)."""


@dataclass(frozen=True)
class WaypointConfig:
    """Parameters of set_waypoints (lengths [m] unless noted)."""

    waypoint_margin: int = 24          # [px] clearance the loop seeks (course name and default)
    min_clearance: float = 0.3         # the loop keeps at least this clearance where the track allows: the car's
    #                                    half width (0.15 m) and a margin of 0.15 m; a narrower gap is refused
    min_start_clearance: float = 0.12  # the start must be this far from any obstacle
    speckle_area: float = 0.0          # [m^2] obstacle components smaller than this are ignored (0: none)
    island_area: float = 1.0           # [m^2] a non-drivable component at least this large is an island
    max_islands: int = 3               # the loop goes around at most this many islands (largest first)
    start_bar: float = 0.6             # half-length of the bar across the start that the loop may not cross
    spacing: float = 3.0               # waypoint spacing on straights
    min_spacing: float = 1.5           # no two waypoints closer than this along the loop
    turn_step: float = 1.0             # [rad] heading change between waypoints in curves
    smooth_window: float = 0.5         # moving-average window applied to the raw loop
    smooth: bool = True                # smooth the loop (clearance and curvature limits) before placing waypoints
    path_clearance: float = PATH_CLEARANCE  # [m] clearance kept by the smoothed loop (at most what the raw loop has)
    kappa_max: float = KAPPA_MAX       # [1/m] curvature target of the smoothed loop
    kappa_limit: float = KAPPA_LIMIT   # [1/m] the car's hard limit (>= kappa_max; default tan(0.2) / 0.325 = 0.62)

    def validate(self):
        for name in ('min_clearance', 'min_start_clearance', 'spacing', 'min_spacing', 'path_clearance', 'kappa_max',
                     'kappa_limit', 'turn_step', 'smooth_window'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.kappa_max > self.kappa_limit:
            raise ValueError(f'kappa_max ({self.kappa_max!r}) must not exceed kappa_limit ({self.kappa_limit!r})')
        if self.max_islands < 1 or not self.start_bar >= 0:
            raise ValueError(f'max_islands must be >= 1 and start_bar >= 0, got {self.max_islands!r}, '
                             f'{self.start_bar!r}')
        if self.waypoint_margin < 1:
            raise ValueError(f'waypoint_margin must be >= 1 px, got {self.waypoint_margin!r}')
        if self.speckle_area < 0 or self.island_area <= 0:
            raise ValueError(f'speckle_area must be >= 0 and island_area > 0, got {self.speckle_area!r}, '
                             f'{self.island_area!r}')


@dataclass(frozen=True, eq=False)
class Waypoints:
    """points: (N, 3) x, y, theta [m, m, rad], points[0] and points[-1] the start pose.
    loop: (M, 2) the closed loop [m] (first point = start, not repeated), loop_s: (M,) arc length [m],
    loop_clearance: (M,) clearance [m] along it, length: loop length [m]."""

    points: np.ndarray
    loop: np.ndarray
    loop_s: np.ndarray
    loop_clearance: np.ndarray
    length: float


def clearance_map(rot: RotatedMap, speckle_area=0.02):
    """(obstacles (nx, ny) bool, D (nx, ny) [m]): obstacles without specks, and the distance to them."""
    obstacles = rot.occupied.copy()
    if speckle_area > 0:
        labels, n = ndimage.label(obstacles, structure=np.ones((3, 3)))
        if n:
            areas = np.bincount(labels.ravel())[1:] * rot.res ** 2
            small = np.concatenate([[False], areas < speckle_area])
            obstacles &= ~small[labels]
    padded = np.pad(~obstacles, 1, constant_values=False)
    dist = ndimage.distance_transform_edt(padded)[1:-1, 1:-1] * rot.res
    return obstacles, dist


def find_loop(rot: RotatedMap, start, config=WaypointConfig(), saturation=None):
    """The closed loop through `start` (x, y, theta) around an obstacle, in driving order.

    saturation: clearance [m] above which space is not preferred (default waypoint_margin * res; np.inf
    gives the pure ridge, the track's centre line). Returns (loop (M, 2) [m], clearance (M,) [m]).
    Raises WaypointError when the start is unusable or no loop exists.
    """
    x0, y0, th0 = (float(v) for v in start)
    if not np.isfinite([x0, y0, th0]).all():
        raise WaypointError(f'start pose must be finite, got {start!r}')
    obstacles, dist = clearance_map(rot, config.speckle_area)
    si, sj = rot.world_to_index(x0, y0)
    if not rot.contains(si, sj):
        raise WaypointError(f'start ({x0:.2f}, {y0:.2f}) lies outside the map')
    if obstacles[si, sj] or dist[si, sj] < config.min_start_clearance:
        raise WaypointError(f'start ({x0:.2f}, {y0:.2f}) is not on free space (clearance {dist[si, sj]:.2f} m, '
                            f'need {config.min_start_clearance:.2f} m)')
    r = min(config.min_clearance, 0.95 * dist[si, sj])
    drivable = dist >= r

    # components of the non-drivable set; the one holding the map border is the outside
    padded = np.pad(~drivable, 1, constant_values=True)
    labels_p, n = ndimage.label(padded, structure=np.ones((3, 3)))
    border = labels_p[0, 0]
    labels = labels_p[1:-1, 1:-1]
    areas = np.bincount(labels.ravel(), minlength=n + 1) * rot.res ** 2
    inner = np.array([k for k in range(1, n + 1) if k != border], dtype=int)
    if inner.size == 0:
        raise WaypointError('no loop: the map has no obstacle inside its free space for a circuit to go around'
                            + _narrowest_gap(rot, start, config))
    order = inner[np.argsort(-areas[inner])]
    islands = [order[0]] + [k for k in order[1:config.max_islands] if areas[k] >= config.island_area]

    # one ray per island, from a point deep inside it, pointing away from the start
    obstacle_dist = ndimage.distance_transform_edt(~drivable)
    rays = []
    for k in islands:
        member = labels == k
        flat = np.flatnonzero(member.ravel())
        pk = np.array(np.unravel_index(flat[np.argmax(obstacle_dist.ravel()[flat])], rot.shape), float)
        e = pk - np.array([si, sj], float)
        norm = np.hypot(*e)
        rays.append((pk, e / norm if norm > 0 else np.array([1.0, 0.0])))

    # a short bar across the start behind which the loop may not leave
    normal = np.array([-np.sin(th0), np.cos(th0)])
    bar = np.zeros(rot.shape, np.uint8)
    half = int(round(config.start_bar / rot.res))
    ends = []
    for sign in (1.0, -1.0):
        t = np.arange(0, half + 1)
        ii = np.rint(si + sign * t * normal[0]).astype(int)
        jj = np.rint(sj + sign * t * normal[1]).astype(int)
        ok = rot.contains(ii, jj)
        ok &= np.cumprod(ok & drivable[np.clip(ii, 0, rot.shape[0] - 1), np.clip(jj, 0, rot.shape[1] - 1)]).astype(bool)
        last = np.flatnonzero(ok)[-1] if ok.any() else 0
        ends.append((int(jj[last]), int(ii[last])))
    cv2.line(bar, ends[0], ends[1], 1, thickness=3)  # cv2 points are (column, row) = (j, i)
    allowed = drivable & (bar == 0)

    ahead = np.array([np.cos(th0), np.sin(th0)])
    src = (int(round(si + 4 * ahead[0])), int(round(sj + 4 * ahead[1])))
    dst = (int(round(si - 4 * ahead[0])), int(round(sj - 4 * ahead[1])))
    for name, (ci_, cj_) in (('ahead of', src), ('behind', dst)):
        if not (rot.contains(ci_, cj_) and allowed[ci_, cj_]):
            raise WaypointError(f'no room {name} the start ({x0:.2f}, {y0:.2f}) to drive')

    sat = config.waypoint_margin * rot.res if saturation is None else saturation
    cost = (sat / np.clip(dist, 1e-3, sat)) ** 2 if np.isfinite(sat) else (1.0 / np.clip(dist, 1e-3, None)) ** 2
    index = -np.ones(rot.shape, np.int64)
    cells = np.flatnonzero(allowed.ravel())
    ncell = cells.size
    index.ravel()[cells] = np.arange(ncell)
    ci, cj = np.unravel_index(cells, rot.shape)
    nlayer = 2 ** len(rays)
    rows, cols, weights = [], [], []
    for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
        ni, nj = ci + di, cj + dj
        ok = (ni >= 0) & (ni < rot.shape[0]) & (nj >= 0) & (nj < rot.shape[1])
        ok[ok] = allowed[ni[ok], nj[ok]]
        a_i, a_j, b_i, b_j = ci[ok], cj[ok], ni[ok], nj[ok]
        a = index[a_i, a_j]
        b = index[b_i, b_j]
        w = np.hypot(di, dj) * rot.res * 0.5 * (cost[a_i, a_j] + cost[b_i, b_j])
        flip = np.zeros(a.size, np.int64)
        for bit, (pk, e) in enumerate(rays):
            ha = e[0] * (a_j - pk[1]) - e[1] * (a_i - pk[0])
            hb = e[0] * (b_j - pk[1]) - e[1] * (b_i - pk[0])
            cross = (ha >= 0) != (hb >= 0)
            f = ha / np.where(cross, ha - hb, 1.0)
            along = e[0] * (a_i + f * di - pk[0]) + e[1] * (a_j + f * dj - pk[1])
            flip |= (cross & (along > 0)).astype(np.int64) << bit
        for layer in range(nlayer):
            rows.append(a + layer * ncell)
            cols.append(b + (layer ^ flip) * ncell)
            weights.append(w)
    rows, cols, weights = np.concatenate(rows), np.concatenate(cols), np.concatenate(weights)
    graph = coo_matrix((weights, (rows, cols)), shape=(ncell * nlayer, ncell * nlayer)).tocsr()
    s_node = index[src]
    d, pred = dijkstra(graph, directed=False, indices=s_node, return_predecessors=True)
    full = nlayer - 1
    t_node = index[dst] + full * ncell
    if not np.isfinite(d[t_node]):
        candidates = [index[dst] + layer * ncell for layer in range(1, nlayer, 2)]
        t_node = min(candidates, key=lambda c: d[c])
    if not np.isfinite(d[t_node]):
        raise WaypointError(f'no loop: no drivable path (clearance >= {r:.2f} m) leads from the start '
                            f'({x0:.2f}, {y0:.2f}) around an obstacle and back' + _narrowest_gap(rot, start, config))
    chain = [t_node]
    while chain[-1] != s_node:
        chain.append(pred[chain[-1]])
    chain = np.array(chain[::-1])
    chain %= ncell
    pi, pj = ci[chain], cj[chain]
    px, py = rot.index_to_world(pi, pj)
    back = _retrace(np.column_stack([px, py]), r)
    if back is not None:
        raise WaypointError(f'no circuit: the only loop around the islands goes out and back along the same way '
                            f'near ({back[0]:.2f}, {back[1]:.2f}), not around the track (is the track blocked '
                            f'or broken somewhere?)')
    loop = np.vstack([[x0, y0], np.column_stack([px, py])])
    loop = _smooth_closed(loop, max(1, int(round(config.smooth_window / rot.res))))
    loop = resample_closed(loop, rot.res * 2)
    loop = np.vstack([[x0, y0], loop[1:]])
    u, v = loop[:, 0] / rot.res + rot.map_origin_x, loop[:, 1] / rot.res + rot.map_origin_y
    return loop, bilinear(dist, u, v)


def _retrace(path, r):
    """Where a closed path (M, 2) [m] that keeps clearance r [m] comes back within r of itself more than 4 r
    along it ((x, y) [m]), else None. Such a path turns with a radius of at least r, so only its neighbours
    along it lie that close: a path that does is an out-and-back spur (a way in and back out), not a circuit."""
    seg = np.hypot(*np.diff(np.vstack([path, path[:1]]), axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    pairs = cKDTree(path).query_pairs(r, output_type='ndarray')
    if not len(pairs):
        return None
    apart = np.abs(s[pairs[:, 0]] - s[pairs[:, 1]])
    apart = np.minimum(apart, seg.sum() - apart)
    far = pairs[apart > 4 * r]
    return tuple(path[far[0, 0]]) if len(far) else None


def _narrowest_gap(rot, start, config):
    """Why no loop keeps min_clearance: '' when there is no circuit at all, else ': the narrowest gap ... at
    (x, y) ...' from the loop that follows the clearance ridge with any clearance (its least clearance
    is half the narrowest gap, the place where the track is too narrow for the car)."""
    if config.min_clearance <= rot.res:
        return ''
    try:
        loop, clearance = find_loop(rot, start, replace(config, min_clearance=rot.res), saturation=np.inf)
    except WaypointError:
        return ''
    k = int(np.argmin(clearance))
    return (f': the narrowest gap of the circuit, {2 * clearance[k]:.2f} m at ({loop[k, 0]:.2f}, '
            f'{loop[k, 1]:.2f}), is below the {2 * config.min_clearance:.2f} m the car needs (its width and a '
            f'margin each side: 2 x min_clearance)')


def _smooth_closed(points, window):
    """Circular moving average over `window` points (odd), keeping point 0 fixed."""
    if window < 3 or len(points) < 2 * window:
        return points
    window |= 1
    k = np.ones(window) / window
    half = window // 2
    ext = np.vstack([points[-half:], points, points[:half]])
    out = np.column_stack([np.convolve(ext[:, c], k, mode='valid') for c in range(2)])
    out[0] = points[0]
    return out


def set_waypoints(rot: RotatedMap, start, config=WaypointConfig()):
    """Waypoints around the circuit through `start` (x, y, theta); see the module docstring. -> Waypoints."""
    config.validate()
    loop, clearance = find_loop(rot, start, config)
    if config.smooth:
        _, dist = clearance_map(rot, 0.0)
        field = ClearanceField(dist, rot.res, rot.map_origin_x, rot.map_origin_y)
        limit = min(config.path_clearance, 0.95 * float(clearance.min()))
        band = SmoothingConfig(clearance=limit, kappa_max=config.kappa_max, kappa_limit=config.kappa_limit,
                               repair_rounds=0)  # waypoints only
        loop = smooth_closed_path(loop, field, band)
        clearance, _ = field(loop)
    kappa, heading = closed_curvature(loop)
    kappa = _smooth_closed(np.column_stack([kappa, kappa]), 7)[:, 0]
    seg = np.hypot(*np.diff(np.vstack([loop, loop[:1]]), axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    length = float(s[-1])
    density = 1.0 / config.spacing + np.abs(kappa) / config.turn_step
    count = np.concatenate([[0.0], np.cumsum(density * seg)])
    n_between = min(max(int(np.floor(count[-1])), 3), int(length / config.min_spacing) + 1)  # none closer anyway
    # spread the integer crossings evenly in "count", leaving half a step free at both ends
    targets = (np.arange(n_between) + 0.5) * count[-1] / n_between
    idx = np.clip(np.searchsorted(count, targets), 0, len(loop) - 1)
    idx = np.unique(idx)
    keep = (s[idx] > config.spacing / 3) & (s[idx] < length - config.spacing / 3)
    idx = idx[keep]
    kept = []
    for k in idx:  # at most a few dozen waypoints
        if (not kept or s[k] - s[kept[-1]] >= config.min_spacing) and length - s[k] >= config.min_spacing:
            kept.append(k)
    idx = np.array(kept, dtype=int)
    start = np.asarray(start, dtype=float)
    mid = np.column_stack([loop[idx], heading[idx]])
    points = np.vstack([start, mid, start])
    return Waypoints(points, loop, s[:-1], clearance, length)


def centre_line(rot: RotatedMap, start, config=WaypointConfig(), smooth_length=1.5):
    """The track's centre line through the start (the clearance ridge: Dijkstra cost 1 / D^2), smoothed by a
    moving average over smooth_length [m]; (M, 2) [m], closed, in driving order."""
    loop, _ = find_loop(rot, start, config, saturation=np.inf)
    loop = resample_closed(loop, 0.05)
    return _smooth_closed(loop, max(3, int(round(smooth_length / 0.05))))
