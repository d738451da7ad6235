"""Loop closure for the particle-filter SLAM: keyframes in a pose graph, closures found by scan-to-submap search.

As Karto's and Cartographer's back ends do, next to the filter's one shared map:
- keyframes: a node per filter update (the best particle's refined pose, base_link in the map frame) that
  keeps the scan's endpoints in base_link; an odometry edge from the previous keyframe with the relative pose
  of the two and the information of the scan match (match_information, per point 1 / loop_point_sigma^2,
  rotated into the previous keyframe's frame) plus the motion model's (so a corridor, which the match does
  not pin along its axis, stays constrained by the odometry there);
- detection (every loop_check_distance of travel): the keyframes at least loop_min_travel behind along the
  trajectory and within loop_search_radius of the current pose are candidates; the nearest one and its
  chain of neighbours within loop_submap_travel make a local submap (their hits, at their graph poses, in a
  hit grid), and the current scan is searched against it exhaustively over a window that grows with the
  travel since the last closure (search_submap: a coarse grid on a wide-capped distance field, then finer
  levels, then Gauss-Newton on the fine field, as scan_correlation's correlative_search and gauss_newton);
- a candidate farther than loop_max_graph_travel from the current keyframe through the graph (odometry
  travel, accepted closures as shortcuts; graph_travel) is not tried: its drift may exceed the capped search
  window, and the alias test cannot see a true place outside the window (Killian: three 12 m aliases);
- acceptance (a wrong closure is worse than none): at least loop_min_score of the scan's hits within
  loop_inlier_distance of a submap wall; a well-conditioned match (smallest eigenvalue of its information at
  least loop_min_eigenvalue correspondences, so no corridor slides); no alias: the best score of the coarse
  grid outside the peak's neighbourhood below loop_alias_ratio times the peak's (a repeated structure, or
  a ridge along a corridor, is refused); and, after optimizing with the closure, its error within
  loop_max_residual sigmas (else the edge is removed and the graph restored). A match that moves the current
  pose by less than loop_min_correction (the old and the new map already agree) adds no edge: it would only
  add the submap match's own noise (and a map rebuild);
- the wide search (loop_wide_growth > 0): for a keyframe far back through the graph the drift may be metres, so
  each old keyframe is a candidate within a radius that grows with its graph travel t from the newest
  (min(loop_wide_growth * t, loop_wide_max_window), at least loop_search_radius; the window at least
  2 loop_wide_alias_distance, so that the alias test below always has poses to compare); when the nearest candidate is
  beyond loop_max_graph_travel (if that is set; else when its window exceeds loop_max_window), its submap is searched over that whole window (and +-min(loop_wide_angle_growth
  * t, loop_wide_max_angle) of yaw) by branch and bound (project4.mapping.wide_search), refined by search_submap
  in a small window around the best pose, and accepted by the checks above plus the wide alias test: no pose
  farther than loop_wide_alias_distance from the best scoring loop_wide_alias_ratio of its score anywhere in
  the window (a corridor slid along itself, a repeated structure, a parallel corridor);
- optimization: project4.mapping.pose_graph (sparse Levenberg-Marquardt, Huber kernel on loop edges).
The caller (ParticleSlam) moves its particles by the correction of the latest keyframe and rebuilds its map
from all keyframes at their optimized poses.

Shapes: points (B, 2) [m] in base_link; poses (3,) or (K, 3) [m, m, rad] in the map frame.
"""
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from project4.geometry import compose, inverse, relative, wrap_angle
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.pose_graph import PoseGraph
from project4.mapping.scan_correlation import (DistanceField, endpoints_in_world, gauss_newton, match_information,
                                               score)
from project4.mapping.wide_search import wide_search

COARSE_LEVELS = 3          # levels of the coarse-to-fine search (each a quarter of the last's steps)
ALIAS_STEPS = 2            # the peak's neighbourhood in the alias test: +-this many coarse steps
ALIAS_PEAKS = 4            # separate peaks of the coarse level refined and compared


class LoopMatch(NamedTuple):
    """A scan-to-submap match: pose (3,) found, inlier fraction, smallest information eigenvalue,
    alias ratio (best score away from the peak / peak score), information (3, 3) [per unit sigma] in the map frame."""
    pose: np.ndarray
    inliers: float
    min_eigenvalue: float
    alias: float
    information: np.ndarray


class Closure(NamedTuple):
    """An accepted loop closure: edge from keyframe `anchor` to keyframe `node`, the match, the correction
    (3,) of the latest keyframe (new pose = compose(correction, old pose)), the largest shift of a keyframe
    [m] (yaw x degeneracy_length included), the keyframe poses (node + 1, 3) before the optimization, and whether
    the wide search found it."""
    anchor: int
    node: int
    match: LoopMatch
    correction: np.ndarray
    max_shift: float
    before: np.ndarray
    wide: bool = False


def rotate_information(info, theta):
    """Information (3, 3) of (x, y, theta) in the map frame -> in a frame turned by theta [rad]."""
    c, s = np.cos(theta), np.sin(theta)
    r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return r.T @ info @ r


def hit_grid(poses, scans, resolution, lo_occ, bounds=None):
    """A LogOddsGrid holding only the hits of scans (list of (B_k, 2) base_link hit points) seen from poses (K, 3).

    Every hit adds lo_occ to its cell and to the cell's hit sums (no free-space tracing: a submap to match
    against, built in milliseconds); bounds (xmin, ymin, xmax, ymax) [m] drops hits outside.
    """
    world = np.concatenate([endpoints_in_world(p, s)[0] for p, s in zip(poses, scans)] or [np.zeros((0, 2))])
    if bounds is not None:
        inside = ((world[:, 0] >= bounds[0]) & (world[:, 1] >= bounds[1])
                  & (world[:, 0] <= bounds[2]) & (world[:, 1] <= bounds[3]))
        world = world[inside]
    if world.shape[0] == 0:
        return None
    lo, hi = world.min(axis=0) - 1.0, world.max(axis=0) + 1.0
    grid = LogOddsGrid(resolution, (lo[0], lo[1], hi[0], hi[1]), lo_occ=lo_occ)
    h, w = grid.shape
    ij = grid.world_to_cell(world)
    lin = np.clip(ij[:, 1], 0, h - 1) * w + np.clip(ij[:, 0], 0, w - 1)
    count = np.bincount(lin, minlength=h * w)
    grid.logodds[:] = np.minimum(count * lo_occ, grid.lo_max).reshape(h, w)
    grid.hits[:] = count.reshape(h, w)
    grid.visits[:] = grid.hits
    grid.hit_w[:] = count.reshape(h, w)
    grid.hit_x[:] = np.bincount(lin, weights=world[:, 0], minlength=h * w).reshape(h, w)
    grid.hit_y[:] = np.bincount(lin, weights=world[:, 1], minlength=h * w).reshape(h, w)
    return grid


def _grid(half, step):
    n = int(np.floor(half / step + 1e-9))
    return np.arange(-n, n + 1) * step


def search_submap(coarse, fine, pose, points, normals, translation_window, angle_window, sigma, inlier_distance,
                  length=1.0):
    """Best pose (LoopMatch) of scan points (B, 2) (normals (B, 2)) against a submap near pose (3,).

    coarse, fine: DistanceFields of the submap (wide and narrow caps). Level 1 scores (score with std
    coarse.cap / 2) a grid of offsets in the pose's frame, +-translation_window [m] at coarse.cap / 2 and
    +-angle_window [rad] at the angle that moves the median point by coarse.cap / 2. The best poses of up to
    ALIAS_PEAKS separate peaks (each outside +-ALIAS_STEPS steps of the ones before) are each refined: the
    next levels search +-1 step around it at a quarter of the steps on the fine field, then Gauss-Newton
    (sigma [m]). The refined pose with the most inliers (hits within inlier_distance [m] of a submap wall)
    is the match; the alias ratio is the best inlier count among the others that refined to another place
    over its own: a corridor's ridge or a repeated structure leaves two places that fit about equally well.
    """
    pose = np.asarray(pose, dtype=float).reshape(3)
    reach = max(float(np.median(np.hypot(points[:, 0], points[:, 1]))), 0.5)
    ts = 0.5 * coarse.cap
    ast = 0.5 * coarse.cap / reach
    # the first level reaches at least 2 steps beyond the peak's neighbourhood, so a runner-up exists
    tw = max(float(translation_window), (ALIAS_STEPS + 2) * ts)
    aw = max(float(angle_window), (ALIAS_STEPS + 2) * ast)

    def scores(field, cand, level_sigma):
        poses = compose(pose, cand)
        return np.concatenate([score(field, poses[i:i + 2048], points, level_sigma, normals)
                               for i in range(0, poses.shape[0], 2048)])

    def offsets(centre, a_half, a_step, t_half, t_step):
        ga, gx, gy = np.meshgrid(_grid(a_half, a_step), _grid(t_half, t_step), _grid(t_half, t_step), indexing='ij')
        return centre + np.stack([gx.ravel(), gy.ravel(), ga.ravel()], axis=1)

    def refine(offset):
        a_step, t_step, level_sigma = ast, ts, 0.5 * coarse.cap
        for _ in range(COARSE_LEVELS - 1):
            level_sigma = max(0.5 * level_sigma, sigma)
            cand = offsets(offset, a_step, a_step / 4, t_step, t_step / 4)
            offset = cand[int(np.argmax(scores(fine, cand, level_sigma)))]
            a_step, t_step = a_step / 4, t_step / 4
        found = gauss_newton(fine, compose(pose, offset)[None, :], points, sigma, normals, iterations=10,
                             huber=2 * sigma)[0]
        d = fine.distance(endpoints_in_world(found, points)[0])
        return found, (float(np.mean(d < inlier_distance)) if d.size else 0.0)

    cand = offsets(np.zeros(3), aw, ast, tw, ts)
    value = scores(coarse, cand, 0.5 * coarse.cap)
    # the best coarse poses of up to ALIAS_PEAKS separate peaks (each outside +-ALIAS_STEPS steps of the ones before)
    left = np.ones(value.size, dtype=bool)
    refined = []
    for _ in range(ALIAS_PEAKS):
        if not left.any():
            break
        k = np.flatnonzero(left)[int(np.argmax(value[left]))]
        refined.append(refine(cand[k]))
        left &= ((np.abs(cand[:, 0] - cand[k, 0]) > ALIAS_STEPS * ts + 1e-9)
                 | (np.abs(cand[:, 1] - cand[k, 1]) > ALIAS_STEPS * ts + 1e-9)
                 | (np.abs(cand[:, 2] - cand[k, 2]) > ALIAS_STEPS * ast + 1e-9))
    refined.sort(key=lambda r: -r[1])
    found, inliers = refined[0]
    alias = 0.0
    for other, other_inliers in refined[1:]:
        apart = relative(found, other)
        if np.hypot(apart[0], apart[1]) > ALIAS_STEPS * ts or abs(apart[2]) > ALIAS_STEPS * ast:   # another place
            alias = max(alias, other_inliers / max(inliers, 1e-12))
    info = match_information(fine, found[None, :], points, fine.cap, length)[0]
    lam = float(np.linalg.eigvalsh(info).min())
    info_rad = info.copy()
    info_rad[2, :] *= length
    info_rad[:, 2] *= length
    return LoopMatch(found, inliers, lam, alias, info_rad)


def rejection(match, config):
    """Why a LoopMatch is refused as a closure ('score', 'eigenvalue' or 'alias'), or None if it is accepted."""
    if match.inliers < config.loop_min_score:
        return 'score'
    if match.min_eigenvalue < config.loop_min_eigenvalue:
        return 'eigenvalue'
    if match.alias > config.loop_alias_ratio:
        return 'alias'
    return None


class LoopCloser:
    """Keyframes, their pose graph, and loop detection (see the module docstring).

    config: SlamConfig (its loop_* fields, delta, lo_occ, kernelSize, degeneracy_length).
    """

    def __init__(self, config):
        self.config = config
        self.graph = PoseGraph(huber=config.loop_huber)
        self.stamps = []
        self.travel = []                  # [m] along the trajectory at each keyframe (as first estimated)
        self.scans = []                   # per keyframe: (endpoints (B, 2) base_link, hit (B,) bool)
        self.hits = []                    # per keyframe: hit points (H, 2) base_link
        self.match_points = []            # per keyframe: (points (M, 2), normals (M, 2)) to match with
        self.closures = []                # accepted Closure records
        self.attempts = 0
        self.rejected = {'far': 0, 'score': 0, 'eigenvalue': 0, 'alias': 0, 'wide_alias': 0, 'agrees': 0,
                         'residual': 0}
        self.wide_attempts = 0            # attempts that used the wide search
        self._last_check = 0.0
        self._last_closure = 0.0          # travel [m] at the last accepted closure

    def __len__(self):
        return len(self.graph)

    @property
    def poses(self):
        """(K, 3) keyframe poses (optimized) in the map frame."""
        return self.graph.poses

    def add_keyframe(self, pose, stamp, endpoints, hit, points, normals, match_info, motion_std):
        """Add the keyframe at pose (3,) with its scan; match_info (3, 3): the scan match's information at pose
        in the map frame in correspondences (theta scaled by degeneracy_length); motion_std (3,) [m, m, rad] of
        the odometry step since the previous keyframe. Returns its index."""
        c = self.config
        pose = np.asarray(pose, dtype=float).reshape(3)
        k = self.graph.add_node(pose)
        self.stamps.append(float(stamp))
        self.scans.append((np.array(endpoints, dtype=float), np.array(hit, dtype=bool)))   # exact: re-traced
        self.hits.append(np.asarray(endpoints)[hit])
        self.match_points.append((np.asarray(points), np.asarray(normals)))
        if k == 0:
            self.travel.append(0.0)
            return k
        prev = self.graph.poses[k - 1]
        self.travel.append(self.travel[-1] + float(np.hypot(*(pose[:2] - prev[:2]))))
        info = np.asarray(match_info, dtype=float).copy()
        info[2, :] *= c.degeneracy_length
        info[:, 2] *= c.degeneracy_length
        info = rotate_information(info, prev[2]) / c.loop_point_sigma ** 2
        info += np.diag(1.0 / np.maximum(np.asarray(motion_std, dtype=float), 1e-3) ** 2)
        self.graph.add_edge(k - 1, k, relative(prev, pose), info)
        return k

    def graph_travel(self, source, limit=np.inf):
        """(K,) [m] shortest travel from keyframe source to every keyframe through the pose graph: odometry edges
        weigh the travel between their keyframes, loop edges nothing (their ends are one place); inf beyond limit."""
        n = len(self.graph)
        s = np.asarray(self.travel)
        loops = np.array(self.graph.loop_edges(), dtype=np.int64).reshape(-1, 2)
        i = np.concatenate([np.arange(n - 1), loops[:, 0]])
        j = np.concatenate([np.arange(1, n), loops[:, 1]])
        w = np.concatenate([np.maximum(np.diff(s), 1e-9), np.full(loops.shape[0], 1e-9)])   # 0 would be no edge
        adjacency = coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
        return dijkstra(adjacency, directed=False, indices=source, limit=limit)

    def _submap(self, anchor, newest, travel=None):
        """Indices of the submap's keyframes: anchor's chain within travel (default loop_submap_travel) [m], all
        older than newest."""
        c = self.config
        s = np.asarray(self.travel)
        old = s <= s[newest] - c.loop_min_travel
        reach = c.loop_submap_travel if travel is None else travel
        chain = np.flatnonzero(old & (np.abs(s - s[anchor]) <= reach))
        # the contiguous run of that chain around the anchor (another pass through the area is another chain)
        breaks = np.flatnonzero(np.diff(chain) > 1)
        starts = np.concatenate([[0], breaks + 1])
        ends = np.concatenate([breaks + 1, [chain.size]])
        run = np.searchsorted(starts, np.searchsorted(chain, anchor), side='right') - 1
        return chain[starts[run]:ends[run]]

    def try_close(self):
        """Look for a loop closure at the newest keyframe; returns a Closure (graph optimized) or None."""
        c = self.config
        k = len(self.graph) - 1
        if k < 1:
            return None
        s = np.asarray(self.travel)
        if s[k] - self._last_check < c.loop_check_distance:
            return None
        self._last_check = s[k]
        poses = self.graph.poses
        old = np.flatnonzero(s <= s[k] - c.loop_min_travel)
        if old.size == 0:
            return None
        dist = np.hypot(*(poses[old, :2] - poses[k, :2]).T)
        near = dist <= c.loop_search_radius
        travel_through = wide_ones = None
        if c.loop_wide_growth > 0:
            travel_through = self.graph_travel(k)[old]
            wide_ones = (travel_through > c.loop_max_graph_travel if c.loop_max_graph_travel > 0
                         else c.loop_wide_growth * travel_through > c.loop_max_window)
            radius = np.maximum(c.loop_search_radius,
                                np.minimum(c.loop_wide_growth * travel_through, c.loop_wide_max_window))
            near = np.where(wide_ones, dist <= radius, near)
        if not near.any():
            return None
        pick = int(np.flatnonzero(near)[np.argmin(dist[near])])
        anchor = int(old[pick])
        wide = wide_ones is not None and bool(wide_ones[pick])
        members = self._submap(anchor, k, c.loop_wide_submap_travel if wide else None)
        points, normals = self.match_points[k]
        if points.shape[0] < 10 or members.size == 0:
            return None
        self.attempts += 1
        if wide:
            match = self._wide_match(k, members, points, normals, travel_through[pick])
            if match is None:
                return None
        else:
            if c.loop_max_graph_travel > 0 and not np.isfinite(self.graph_travel(k, c.loop_max_graph_travel)[anchor]):
                self.rejected['far'] += 1
                return None
            since = s[k] - max(s[anchor], self._last_closure)
            window = min(c.loop_search_window + c.loop_window_growth * since, c.loop_max_window)
            angle = min(c.loop_search_angle + c.loop_angle_growth * since, c.loop_max_angle)
            match = self._match(k, members, poses[k], points, normals, window, angle)
            if match is None:
                return None
        reason = rejection(match, c)
        if reason is not None:
            self.rejected[reason] += 1
            return None
        offset = relative(poses[k], match.pose)
        if np.hypot(offset[0], offset[1]) + abs(offset[2]) * c.degeneracy_length < c.loop_min_correction:
            self.rejected['agrees'] += 1      # the maps already agree here: the edge would add only its own noise
            return None
        before = self.graph.poses.copy()
        info = rotate_information(match.information, poses[anchor, 2]) / c.loop_point_sigma ** 2
        self.graph.add_edge(anchor, k, relative(poses[anchor], match.pose), info, robust=True)
        self.graph.optimize(iterations=c.loop_optimize_iterations)
        residual = float(np.sqrt(self.graph.chi2()[-1]))
        if residual > c.loop_max_residual:
            self.graph.remove_last_edge()
            self.graph.set_poses(before)
            self.rejected['residual'] += 1
            return None
        after = self.graph.poses
        correction = compose(after[k], inverse(before[k]))
        shift = float(np.max(np.hypot(*(after[:, :2] - before[:, :2]).T)
                             + np.abs(wrap_angle(after[:, 2] - before[:, 2])) * c.degeneracy_length))
        self._last_closure = s[k]
        closure = Closure(anchor, k, match, correction, shift, before, wide)
        self.closures.append(closure)
        return closure

    def _match(self, k, members, guess, points, normals, window, angle):
        """search_submap of keyframe k's points (M, 2) against the submap of members around guess (3,) within
        +-window [m], +-angle [rad]: a LoopMatch, or None if no submap hit is in reach."""
        c = self.config
        poses = self.graph.poses
        margin = max(float(np.hypot(points[:, 0], points[:, 1]).max()), 1.0) + window + 1.0
        bounds = (guess[0] - margin, guess[1] - margin, guess[0] + margin, guess[1] + margin)
        grid = hit_grid(poses[members], [self.hits[m] for m in members], c.delta, c.lo_occ, bounds)
        if grid is None:
            return None
        coarse = DistanceField(grid, c.loop_coarse_cap, 0.0)
        fine = DistanceField(grid, (c.kernelSize + 1) * c.delta, 0.0)
        return search_submap(coarse, fine, guess, points, normals, window, angle, 0.5 * c.loop_inlier_distance,
                             c.loop_inlier_distance, c.degeneracy_length)

    def _wide_match(self, k, members, points, normals, travel_through):
        """The wide search (module docstring) for keyframe k against the submap of members, its window from the
        graph travel [m] between them: the refined LoopMatch, or None (counted as rejected) if it aliases."""
        c = self.config
        self.wide_attempts += 1
        poses = self.graph.poses
        # at least 2 alias distances wide, so that the alias test always has poses to compare with
        window = max(min(c.loop_wide_growth * travel_through, c.loop_wide_max_window),
                     2.0 * c.loop_wide_alias_distance)
        angle = min(max(c.loop_wide_angle_growth * travel_through, c.loop_search_angle), c.loop_wide_max_angle)
        world = np.concatenate([endpoints_in_world(poses[m], self.hits[m])[0] for m in members])
        margin = float(np.hypot(points[:, 0], points[:, 1]).max()) + window + 1.0
        world = world[np.all(np.abs(world - poses[k, :2]) <= margin, axis=1)]
        if world.shape[0] < 10:
            return None
        found = wide_search(world, poses[k], points, window, angle, c.loop_wide_resolution, c.loop_wide_sigma,
                            c.loop_wide_alias_distance, 0.5 * c.loop_wide_alias_ratio)
        if found.runner_up > c.loop_wide_alias_ratio * found.score:
            self.rejected['wide_alias'] += 1
            return None
        return self._match(k, members, found.pose, points, normals, c.loop_search_window, c.loop_search_angle)
