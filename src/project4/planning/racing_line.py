"""Minimum-curvature line inside the corridor (the racing line of the F1TENTH racing stacks).

The line is the reference path (a closed loop, resampled at `ds`) moved sideways by an offset alpha_i
along its left unit normal n_i. To first order in alpha (arc length s, signed curvature kappa, positive
turning left) the moved line's curvature is

    kappa'(s) = kappa(s) + alpha''(s) + kappa(s)^2 alpha(s),

so the sum of kappa'^2 is a linear least-squares problem in alpha, with bounds lo_i <= alpha_i <= hi_i:
the stretch of the normal through p_i whose clearance is at least `clearance` (the corridor minus the
margin, found by sampling the clearance field across the corridor, in the free stretch through p_i);
where the corridor is narrower than 2 x clearance, the stretch keeps at least `min_room` less than its widest clearance). A small weight on
alpha makes the solution unique on straights (where any linear offset is free). The problem is solved by
a primal active-set method on the sparse normal equations (box_least_squares) and re-linearised
`iterations` times around the new line, each step's offset limited to `step` [m] (the linearisation holds
for small offsets).

Method: Heilmeier et al., "Minimum curvature trajectory planning and control for an autonomous race car",
Vehicle System Dynamics 58(10), 2020 (a quadratic programme in the lateral offsets, iterated); here the
curvature's first variation is written in arc length instead of through splines.
"""
from dataclasses import dataclass

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import spsolve

from project4.planning.polyline import closed_curvature, resample_closed
from project4.planning.smoothing import PATH_CLEARANCE


@dataclass(frozen=True)
class RacingLineConfig:
    """Parameters of the minimum-curvature line (lengths [m])."""

    ds: float = 0.2                 # point spacing
    clearance: float = PATH_CLEARANCE  # distance kept from every obstacle
    min_room: float = 0.02          # where the corridor is narrower than 2 clearance, keep this much less than
    #                                 its widest clearance across
    reach: float = 2.5              # search for the walls this far either side of the line
    iterations: int = 8             # re-linearisations
    step: float = 0.6               # largest offset per iteration
    offset_weight: float = 1e-3     # [1/m^2 per m^-2] weight of alpha^2 against kappa^2 (uniqueness)

    def validate(self):
        for name in ('ds', 'clearance', 'reach', 'step', 'min_room'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.iterations < 1 or not (np.isfinite(self.offset_weight) and self.offset_weight >= 0):
            raise ValueError(f'iterations must be >= 1 and offset_weight >= 0, got {self.iterations!r}, '
                             f'{self.offset_weight!r}')


def corridor_bounds(points, normals, field, clearance, reach, min_room, step):
    """(lo (M,), hi (M,)) [m]: the offsets along normals (M, 2) from points (M, 2) that keep `clearance` of
    the ClearanceField `field`, in the run of such offsets nearest 0 (sampled every field.res / 2 up to
    +-reach, within the free stretch through the point); lowered to the widest clearance across less min_room
    where the corridor is narrower."""
    t = np.arange(-reach, reach + 1e-9, field.res / 2)
    q = points[:, None, :] + t[None, :, None] * normals[:, None, :]
    d, _ = field(q.reshape(-1, 2))
    d = d.reshape(q.shape[:2])
    idx = np.arange(t.size)
    rows = np.arange(len(points))
    zero = int(np.argmin(np.abs(t)))

    def run_around(mask, j):
        """Per row, the first and last index of the run of True in mask (M, T) that holds index j (M,)."""
        left = np.maximum.accumulate(np.where(mask, -1, idx), axis=1)[rows, j] + 1
        right = np.minimum.accumulate(np.where(mask, t.size, idx)[:, ::-1], axis=1)[:, ::-1][rows, j] - 1
        return left, right

    # only the free stretch through the point counts (a ray may cross a wall into another part of the track)
    a, b = run_around(d > 0.5 * field.res, np.full(len(points), zero))
    reachable = (idx[None, :] >= a[:, None]) & (idx[None, :] <= b[:, None])
    need = np.minimum(clearance, np.where(reachable, d, 0.0).max(axis=1) - min_room)[:, None]
    ok = (d >= need) & reachable
    j0 = np.argmin(np.where(ok, np.abs(t), np.inf), axis=1)
    left, right = run_around(ok, j0)
    none = ~ok.any(axis=1)
    left[none], right[none] = zero, zero
    lo, hi = t[left], t[right]
    # the run may lie beside 0 (the point is within the clearance): the offset may go there
    lo, hi = np.minimum(lo, 0.0), np.maximum(hi, 0.0)
    return np.clip(lo, -step, 0.0), np.clip(hi, 0.0, step)


def box_least_squares(a, b, lo, hi, max_rounds=60):
    """argmin ||a x - b||^2 subject to lo <= x <= hi; a: sparse (m, n), b: (m,), lo, hi: (n,).

    Primal active set (Nocedal and Wright, Numerical Optimization, 2nd ed., sec. 16.5): solve the normal
    equations for the free variables with the others at their bounds, fix the free ones that leave their box,
    free the fixed ones whose gradient points into it; each round is one sparse solve. Should the active set
    not settle within max_rounds, the best of the rounds' iterates clipped to the box (and x = 0 when
    0 lies in the box) is returned."""
    q = (a.T @ a).tocsc()
    c = a.T @ b
    n = len(lo)
    at_lo, at_hi = np.zeros(n, bool), np.zeros(n, bool)
    tol = 1e-9
    x = np.zeros(n)

    def cost(v):
        r = a @ v - b
        return float(r @ r)

    best = np.clip(np.zeros(n), lo, hi)
    best_cost = cost(best)
    for _ in range(max_rounds):
        fixed = at_lo | at_hi
        x = np.where(at_lo, lo, np.where(at_hi, hi, 0.0))
        free = ~fixed
        if free.any():
            rhs = c[free] - q[free][:, fixed] @ x[fixed]
            x[free] = spsolve(q[free][:, free].tocsc(), rhs)
        below, above = free & (x < lo - tol), free & (x > hi + tol)
        g = q @ x - c
        release = (at_lo & (g < -tol)) | (at_hi & (g > tol))
        if not (below.any() or above.any() or release.any()):
            return np.clip(x, lo, hi)
        clipped = np.clip(x, lo, hi)
        c_clipped = cost(clipped)
        if c_clipped < best_cost:
            best, best_cost = clipped, c_clipped
        at_lo = (at_lo | below) & ~release
        at_hi = (at_hi | above) & ~release
    return best


def min_curvature_line(path, field, config=RacingLineConfig()):
    """The minimum-curvature closed line (K, 2) [m] near the closed path (M, 2) inside the corridor of the
    ClearanceField `field` (see the module docstring), resampled at config.ds from near path[0]."""
    config.validate()
    path = np.asarray(path, dtype=float)[:, :2]
    anchor = path[0].copy()
    p = resample_closed(path, config.ds)
    for _ in range(config.iterations):
        kappa, heading = closed_curvature(p)
        normals = np.column_stack([-np.sin(heading), np.cos(heading)])
        n = len(p)
        h = float(np.hypot(*np.diff(np.vstack([p, p[:1]]), axis=0).T).mean())
        lo, hi = corridor_bounds(p, normals, field, config.clearance, config.reach, config.min_room, config.step)
        k = np.arange(n)
        second = sparse.coo_matrix((np.concatenate([np.full(n, -2.0), np.ones(n), np.ones(n)]) / h ** 2,
                                    (np.tile(k, 3), np.concatenate([k, (k - 1) % n, (k + 1) % n]))),
                                   shape=(n, n))
        a = (second + sparse.diags(kappa ** 2)).tocsr()
        a = sparse.vstack([a, np.sqrt(config.offset_weight) * sparse.identity(n)]).tocsr()
        b = np.concatenate([-kappa, np.zeros(n)])
        alpha = box_least_squares(a, b, lo, hi)
        p = resample_closed(p + alpha[:, None] * normals, config.ds)
    k0 = int(np.argmin(np.hypot(*(p - anchor).T)))
    return resample_closed(np.roll(p, -k0, 0), config.ds)
