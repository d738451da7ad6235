"""How soon the scans can tell a start place from its best rival: the observability ceiling of global localization.

A car starts at pose x_0 and drives the path x_0 ... x_K (ground truth, map frame), taking one scan z_k at
each pose. A *rival* is a rigid move T of the whole path, rival start r_0 = T (+) x_0, rival poses
r_k = r_0 (+) (x_0^-1 (+) x_k): the same odometry, so a filter cannot tell the two apart by the motion, only
by the scans. The evidence for the truth against the rival after k scans is the untempered log-likelihood
ratio

    LLR_k = sum_{j <= k} [log p(z_j | x_j) - log p(z_j | r_j)],   log p(z | x) = sum_beams log pz

with amcl's likelihood-field pz (z_hit exp(-d^2 / 2 sigma_hit^2) + z_rand / range_max, the model the
filter's lost regime and its hypothesis scores use; likelihood_field.py) and the beams amcl selects
(laser_max_beams). A pose off the map's free space has log p = -inf (the filter's free_space_only). The
ceiling at travel s is the LLR against the *best* rival for that travel (the maximum of sum log p(z_j | r_j)
over every rigid start r_0 outside the truth's own neighbourhood: within `exclude_xy` and `exclude_a` of x_0):
when it stays below a few nats, no filter fed these scans can be sure which of the two is true.
The search is a heuristic (a coarse grid, then a local refinement): a rival it misses would only lower the
ratio, so the figures are an upper bound of the evidence, and the place may be even harder than they say.

Search (best_rivals): a coarse grid of start poses over every free cell of the map (coarse_xy metres,
coarse_a radians of yaw) scored on every `coarse_every`-th scan; for each travel horizon the best few
distinct coarse poses (greedy non-maximum suppression) are refined by a vectorized pattern search on every
scan up to that horizon. ratio_curves() then gives LLR_k against the best refined rival at every scan k.

Shapes: poses (3,) / (N, 3) (x [m], y [m], yaw [rad]); paths (K, 3); fits (M, K) sums of log pz [nats].
No plotting, no ROS (tools/alias_evidence prints the figures).
"""
from typing import List, NamedTuple, Sequence

import numpy as np

from project4.geometry import compose, relative, wrap_angle
from project4.localization.beams import Beams

CHUNK = 65536   # poses scored per call of the laser model (memory: CHUNK x beams float32 endpoints)


class RivalSet(NamedTuple):
    """Refined rival start poses (R, 3) and their per-scan fits (R, K) [nats]; truth_fit (K,) [nats]."""
    starts: np.ndarray
    fits: np.ndarray
    truth_fit: np.ndarray


def free_mask(occupancy_map, poses):
    """(N,) bool: the position of each pose (N, 3) lies in a free cell of the map (outside: False)."""
    poses = np.asarray(poses, dtype=float)
    i, j = occupancy_map.world_to_cell(poses[:, 0], poses[:, 1])
    inside = occupancy_map.contains(i, j)
    out = np.zeros(len(poses), dtype=bool)
    out[inside] = occupancy_map.free[j[inside], i[inside]]
    return out


def scan_log_likelihood(model, occupancy_map, poses, beams: Beams, laser_pose):
    """(N,) sum over the used beams of log pz for base poses (N, 3) (-inf off free space).

    model: a likelihood-field model (likelihood_field.py, `mean_log_likelihood`); laser_pose (3,) in base_link.
    """
    poses = np.asarray(poses, dtype=float)
    used = int(np.count_nonzero(np.isfinite(beams.ranges) & (beams.ranges < beams.range_max)))
    out = np.empty(len(poses))
    for a in range(0, len(poses), CHUNK):
        p = poses[a:a + CHUNK]
        out[a:a + CHUNK] = used * model.mean_log_likelihood(p, beams, laser_pose)
    out[~free_mask(occupancy_map, poses)] = -np.inf
    return out


def path_fits(model, occupancy_map, starts, path, beams: Sequence[Beams], laser_pose, scans=None):
    """(M, len(scans)) fits of the rigid moves of `path` (K, 3) that start at `starts` (M, 3).

    Column c is scan k = scans[c] (default: every scan): sum log pz of beams[k] at starts (+) (path[0]^-1 (+) path[k]).
    """
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    path = np.asarray(path, dtype=float)
    scans = np.arange(len(path)) if scans is None else np.asarray(scans, dtype=int)
    if len(beams) != len(path):
        raise ValueError(f'{len(beams)} scans for a path of {len(path)} poses: one scan per pose')
    rel = relative(path[0], path[scans])
    out = np.empty((len(starts), len(scans)))
    for c, k in enumerate(scans):
        out[:, c] = scan_log_likelihood(model, occupancy_map, compose(starts, rel[c]), beams[k], laser_pose)
    return out


def coarse_starts(occupancy_map, step_xy, step_a):
    """(M, 3) start poses: the centres of free cells on a grid of about step_xy [m], yaws every step_a [rad]."""
    stride = max(1, int(round(step_xy / occupancy_map.resolution)))
    free = occupancy_map.free
    j, i = np.nonzero(free[::stride, ::stride])
    x, y = occupancy_map.map_to_world(i * stride + 0.5, j * stride + 0.5)
    yaws = wrap_angle(np.arange(0.0, 2.0 * np.pi - 1e-9, step_a) + occupancy_map.origin[2])
    xy = np.repeat(np.column_stack([x, y]), len(yaws), axis=0)
    return np.column_stack([xy, np.tile(yaws, len(x))])


def outside_truth(starts, truth, exclude_xy, exclude_a):
    """(M,) bool: start poses not within exclude_xy [m] AND exclude_a [rad] of the truth's start (3,)."""
    d = np.hypot(starts[:, 0] - truth[0], starts[:, 1] - truth[1])
    da = np.abs(wrap_angle(starts[:, 2] - truth[2]))
    return ~((d < exclude_xy) & (da < exclude_a))


def distinct_best(starts, scores, n, min_xy, min_a, pool=4000):
    """Indices of up to n highest finite scores whose starts are at least min_xy [m] or min_a [rad] apart
    (greedy non-maximum suppression over the best `pool`)."""
    finite = np.flatnonzero(np.isfinite(scores))
    if finite.size == 0:
        return np.zeros(0, dtype=int)
    top = finite[np.argsort(-scores[finite])[:pool]]
    chosen: List[int] = []
    for k in top:   # stops after n picks; the pool is a few thousand at most
        p = starts[k]
        if all(np.hypot(*(starts[c, :2] - p[:2])) >= min_xy or abs(wrap_angle(starts[c, 2] - p[2])) >= min_a
               for c in chosen):
            chosen.append(int(k))
            if len(chosen) == n:
                break
    return np.array(chosen, dtype=int)


def refine(model, occupancy_map, starts, horizons, path, beams, laser_pose, truth, exclude_xy, exclude_a,
           step_xy=0.075, step_a=0.026, min_step_xy=0.004, min_step_a=0.0008, iterations=30):
    """Pattern search (all 27 moves of -1/0/+1 step in x, y, yaw; halve the steps when none improves) of each
    start (S, 3) for the fit summed over scans 0..horizons[s] (S,) of path (K, 3). Starts that would enter
    the truth's neighbourhood do not move there. Returns (refined starts (S, 3), their objective (S,))."""
    starts = np.array(starts, dtype=float)
    horizons = np.asarray(horizons, dtype=int)
    s_count = len(starts)
    if s_count == 0:
        return starts, np.zeros(0)
    mask = (np.arange(len(path))[None, :] <= horizons[:, None])   # (S, K)
    moves = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing='ij'), -1).reshape(-1, 3)
    moves = moves[np.any(moves != 0, axis=1)].astype(float)   # (26, 3)
    steps = np.tile([step_xy, step_xy, step_a], (s_count, 1))

    def objective(p, m):
        f = path_fits(model, occupancy_map, p, path, beams, laser_pose)
        f = np.where(m, f, 0.0).sum(axis=1)
        ok = outside_truth(p, truth, exclude_xy, exclude_a)
        return np.where(ok, f, -np.inf)

    best = objective(starts, mask)
    for _ in range(iterations):
        active = (steps[:, 0] >= min_step_xy) | (steps[:, 2] >= min_step_a)
        if not active.any():
            break
        idx = np.flatnonzero(active)
        cand = starts[idx, None, :] + moves[None, :, :] * steps[idx, None, :]   # (A, 26, 3)
        cand[..., 2] = wrap_angle(cand[..., 2])
        f = objective(cand.reshape(-1, 3), np.repeat(mask[idx], len(moves), axis=0)).reshape(len(idx), -1)
        k = np.argmax(f, axis=1)
        gain = f[np.arange(len(idx)), k] > best[idx] + 1e-9
        moved = idx[gain]
        starts[moved] = cand[gain, k[gain]]
        best[moved] = f[gain, k[gain]]
        stay = idx[~gain]
        steps[stay] *= 0.5
    return starts, best


def best_rivals(model, occupancy_map, path, beams, laser_pose, exclude_xy=0.5, exclude_a=0.2, coarse_xy=0.15,
                coarse_a=np.radians(3.0), coarse_every=10, per_horizon=4, rival_xy=0.5, rival_a=0.3):
    """The best rigid rivals of the path (K, 3) with scans beams (K,) (see the module doc).

    Coarse grid (coarse_starts) scored on scans 0, coarse_every, 2 coarse_every, ...; per coarse horizon the
    per_horizon best distinct starts (rival_xy / rival_a apart) outside the truth's neighbourhood are refined
    for that horizon. Returns a RivalSet (refined starts, duplicates merged).
    """
    path = np.asarray(path, dtype=float)
    truth = path[0]
    k_total = len(path)
    coarse_scans = np.arange(0, k_total, coarse_every)
    grid = coarse_starts(occupancy_map, coarse_xy, coarse_a)
    grid = grid[outside_truth(grid, truth, exclude_xy, exclude_a)]
    cum = np.cumsum(path_fits(model, occupancy_map, grid, path, beams, laser_pose, coarse_scans), axis=1)
    seeds, horizons = [], []
    for c in range(1, len(coarse_scans)):
        pick = distinct_best(grid, cum[:, c], per_horizon, rival_xy, rival_a)
        seeds.append(grid[pick])
        horizons.extend([min(k_total - 1, coarse_scans[c] + coarse_every - 1)] * len(pick))
    seeds = np.concatenate(seeds) if seeds else np.zeros((0, 3))
    # the same coarse start picked for several horizons: refine it once, for the longest
    key = np.round(seeds / [coarse_xy / 2, coarse_xy / 2, coarse_a / 2]).astype(np.int64)
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    hz = np.zeros(len(first), dtype=int)
    np.maximum.at(hz, inv.ravel(), np.asarray(horizons, dtype=int))
    starts, _ = refine(model, occupancy_map, seeds[first], hz, path, beams, laser_pose, truth, exclude_xy,
                       exclude_a, step_xy=coarse_xy / 2, step_a=coarse_a / 2)
    return rival_set(model, occupancy_map, starts, path, beams, laser_pose)


def rival_set(model, occupancy_map, starts, path, beams, laser_pose):
    """RivalSet of the given rival starts (R, 3) for path (K, 3) and scans beams (K,)."""
    fits = path_fits(model, occupancy_map, starts, path, beams, laser_pose)
    truth_fit = path_fits(model, occupancy_map, np.asarray(path)[:1], path, beams, laser_pose)[0]
    return RivalSet(np.asarray(starts, dtype=float), fits, truth_fit)


def rerefine(model, occupancy_map, rivals: RivalSet, path, beams, laser_pose, exclude_xy=0.5, exclude_a=0.2,
             step_xy=0.02, step_a=0.005):
    """The rivals' starts refined again for other scans or beams (noisy scans, all beams), each for the whole
    path, from small steps; returns the new RivalSet."""
    k = len(path) - 1
    starts, _ = refine(model, occupancy_map, rivals.starts, np.full(len(rivals.starts), k), path, beams,
                       laser_pose, np.asarray(path)[0], exclude_xy, exclude_a, step_xy=step_xy, step_a=step_a,
                       iterations=12)
    return rival_set(model, occupancy_map, np.concatenate([rivals.starts, starts]), path, beams, laser_pose)


def ratio_curves(rivals: RivalSet):
    """(LLR (K,) [nats] against the best rival at each scan, index (K,) of that rival in rivals.starts).

    LLR_k = sum_{j<=k} truth_fit_j - max_r sum_{j<=k} fits[r, j] (+inf when no rival is possible)."""
    if len(rivals.starts) == 0:
        return np.full(len(rivals.truth_fit), np.inf), np.full(len(rivals.truth_fit), -1)
    cum = np.cumsum(rivals.fits, axis=1)
    best = np.argmax(cum, axis=0)
    return np.cumsum(rivals.truth_fit) - cum[best, np.arange(cum.shape[1])], best


def leading(rivals: RivalSet, top=3):
    """Indices of the rivals that are the best at some scan, plus the `top` best over the whole path."""
    if len(rivals.starts) == 0:
        return np.zeros(0, dtype=int)
    _, best = ratio_curves(rivals)
    total = np.cumsum(rivals.fits, axis=1)[:, -1]
    return np.union1d(np.unique(best), np.argsort(-total)[:top])


def subset(rivals: RivalSet, idx):
    """The RivalSet of the rivals idx only."""
    return RivalSet(rivals.starts[idx], rivals.fits[idx], rivals.truth_fit)


def first_for_good(values, threshold):
    """Smallest index from which values (K,) stay above threshold to the end, or None."""
    above = np.asarray(values) > threshold
    if not above[-1]:
        return None
    below = np.flatnonzero(~above)
    return 0 if below.size == 0 else int(below[-1] + 1)
