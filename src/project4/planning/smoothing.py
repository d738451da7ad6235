"""Smoothing a closed path under a clearance and a curvature limit (an elastic band on the clearance field).

The path is a closed polyline resampled at `ds` [m]. Each iteration moves every point by
    shorten * (p[k-1] - 2 p[k] + p[k+1])                       (curve shortening: pulls the loop taut)
  - bend * (p[k-2] - 4 p[k-1] + 6 p[k] - 4 p[k+1] + p[k+2])   (gradient of the squared curvature: spreads turns)
then projects the constraints: a point whose discrete curvature exceeds kappa_max is moved toward the
midpoint of its neighbours by the excess share, and a point closer than `clearance` to an obstacle is pushed
out along the gradient of the distance field. The result is a taut, minimum-curvature racing line inside the
clearance corridor: on a circuit it is the shortcut-and-smooth of the RRT's arcs.

The clearance push has the last word, so where the corridor is narrow (a box corner beside a wall) the band
can end with a kink above the curvature limit. The repair then runs while max |kappa| > kappa_limit (the hard
limit: tan(max_alpha) / L, the RRT's sharpest arc): around every point above it, within repair_radius, the
curve-shortening tension is lowered by repair_tension_step per round (the taut line is what pulls the path
against the corner) and the clearance target by repair_clearance_step per round, never below min_clearance;
the curvature projection there also moves the two neighbours outward (the least-squares change of the second
difference, which spreads the turn), and the band runs repair_iterations more iterations. Paths that meet the
limit after the first pass are returned unchanged. `smooth_closed_path` returns the path; whether it meets
the limits is for the caller to check (`path_report`, planning.circuit). `ClearanceField` samples the
distance transform bilinearly in the course's rotated layout.
"""
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from project4.planning.polyline import closed_curvature, resample_closed
from project4.planning.rrt import RRTConfig

PATH_CLEARANCE = 0.4  # [m] the car's smoothed-path clearance: the one default of MainConfig.path_clearance,
#                       WaypointConfig.path_clearance and SmoothingConfig.clearance
KAPPA_LIMIT = float(np.tan(RRTConfig.max_alpha) / RRTConfig.wheelbase)  # [1/m] 0.624: the RRT's sharpest arc
KAPPA_MAX = 0.55      # [1/m] the smoothed path's curvature target: the one default of MainConfig.kappa_max,
#                       WaypointConfig.kappa_max and SmoothingConfig.kappa_max


def bilinear(field, u, v):
    """Sample (nx, ny) `field` at fractional indices (u, v), clamped to the grid."""
    nx, ny = field.shape
    u = np.clip(u, 0, nx - 1.001)
    v = np.clip(v, 0, ny - 1.001)
    i0 = np.floor(u).astype(int)
    j0 = np.floor(v).astype(int)
    fu, fv = u - i0, v - j0
    return (field[i0, j0] * (1 - fu) * (1 - fv) + field[i0 + 1, j0] * fu * (1 - fv)
            + field[i0, j0 + 1] * (1 - fu) * fv + field[i0 + 1, j0 + 1] * fu * fv)


@dataclass(frozen=True)
class SmoothingConfig:
    """Elastic-band parameters."""

    ds: float = 0.2            # [m] point spacing while smoothing
    iterations: int = 800
    shorten: float = 0.005     # weight of curve shortening per iteration (<= 0.5)
    bend: float = 0.06         # weight of the curvature term per iteration (<= 1/16)
    clearance: float = PATH_CLEARANCE  # [m] required distance from obstacles
    kappa_max: float = KAPPA_MAX  # [1/m] curvature target (at most kappa_limit)
    resample_every: int = 25
    kappa_limit: float = KAPPA_LIMIT    # [1/m] hard curvature limit the repair enforces (>= kappa_max)
    min_clearance: float = 0.36         # [m] the repair lowers the clearance no further (the course's margin,
    #                                     5 px = 0.25 m square dilation, reaches 0.25 sqrt(2) = 0.354 m)
    repair_rounds: int = 12             # at most this many repair rounds (0: no repair)
    repair_iterations: int = 200        # band iterations per repair round
    repair_radius: float = 1.0          # [m] reach of a repair around a point above kappa_limit
    repair_clearance_step: float = 0.02  # [m] clearance lowered per round there
    repair_tension_step: float = 0.25   # share of the shortening weight removed per round there

    def validate(self):
        for name in ('ds', 'clearance', 'kappa_max', 'kappa_limit', 'min_clearance', 'repair_radius'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.kappa_max > self.kappa_limit:
            raise ValueError(f'kappa_max ({self.kappa_max!r}) must not exceed kappa_limit ({self.kappa_limit!r})')
        if not 0 <= self.shorten <= 0.5 or not 0 <= self.bend <= 1.0 / 16:
            raise ValueError(f'shorten must lie in [0, 0.5] and bend in [0, 1/16], got {self.shorten!r}, {self.bend!r}')
        if not (0 <= self.repair_clearance_step and 0 <= self.repair_tension_step <= 1):
            raise ValueError(f'repair_clearance_step must be >= 0 and repair_tension_step in [0, 1], got '
                             f'{self.repair_clearance_step!r}, {self.repair_tension_step!r}')
        if self.repair_rounds < 0 or self.repair_iterations < 0:
            raise ValueError(f'repair_rounds and repair_iterations must be >= 0, got {self.repair_rounds!r}, '
                             f'{self.repair_iterations!r}')
        if self.iterations < 0 or self.resample_every < 1:
            raise ValueError(f'iterations must be >= 0 and resample_every >= 1, got {self.iterations!r}, '
                             f'{self.resample_every!r}')


class ClearanceField:
    """Distance to obstacles [m] and its gradient, bilinear in the rotated layout (i along x, j along y)."""

    def __init__(self, dist, res, map_origin_x, map_origin_y):
        self.dist = np.asarray(dist, dtype=float)
        self.res = float(res)
        self.origin = (float(map_origin_x), float(map_origin_y))
        smooth = ndimage.gaussian_filter(self.dist, 1.0)
        self.gx, self.gy = np.gradient(smooth, self.res)

    def __call__(self, points):
        """points (M, 2) [m] -> (clearance (M,) [m], unit gradient (M, 2))."""
        u = points[:, 0] / self.res + self.origin[0]
        v = points[:, 1] / self.res + self.origin[1]
        d = bilinear(self.dist, u, v)
        g = np.column_stack([bilinear(self.gx, u, v), bilinear(self.gy, u, v)])
        g /= np.maximum(np.hypot(g[:, 0], g[:, 1]), 1e-9)[:, None]
        return d, g

    def indices(self, points):
        """Fractional grid indices (u, v) of world points (M, 2) [m]."""
        return points[:, 0] / self.res + self.origin[0], points[:, 1] / self.res + self.origin[1]

    def stamp(self, points, radius):
        """(nx, ny) weights in [0, 1]: 1 at the cells of points (M, 2) [m], falling linearly to 0 at radius [m]."""
        mask = np.zeros(self.dist.shape, bool)
        u, v = self.indices(points)
        mask[np.clip(np.rint(u).astype(int), 0, mask.shape[0] - 1),
             np.clip(np.rint(v).astype(int), 0, mask.shape[1] - 1)] = True
        return np.clip(1.0 - ndimage.distance_transform_edt(~mask) * self.res / radius, 0.0, 1.0)


def _band(p, field, config, iterations, slack=None, relax=None):
    """`iterations` elastic-band iterations on the closed path p (M, 2).

    slack, relax: None (the plain band) or (nx, ny) grids of the repair: the share of the shortening weight
    removed [0, 1] and the clearance reduction [m]; with them the curvature projection also spreads the
    correction to the neighbours."""
    repair = slack is not None
    for it in range(iterations):
        prev1, next1 = np.roll(p, 1, 0), np.roll(p, -1, 0)
        prev2, next2 = np.roll(p, 2, 0), np.roll(p, -2, 0)
        lap = prev1 + next1 - 2 * p
        bil = prev2 - 4 * prev1 + 6 * p - 4 * next1 + next2
        shorten = config.shorten
        if repair:
            shorten = config.shorten * (1.0 - bilinear(slack, *field.indices(p)))[:, None]
        p = p + shorten * lap - config.bend * bil
        # curvature limit: discrete kappa ~ 2 |p - mid| / h^2 with h the mean neighbour spacing
        mid = 0.5 * (np.roll(p, 1, 0) + np.roll(p, -1, 0))
        h = 0.5 * (np.hypot(*(p - np.roll(p, 1, 0)).T) + np.hypot(*(p - np.roll(p, -1, 0)).T))
        off = p - mid
        kappa = 2 * np.hypot(off[:, 0], off[:, 1]) / np.maximum(h, 1e-9) ** 2
        excess = np.clip(1 - config.kappa_max / np.maximum(kappa, 1e-12), 0, 1)[:, None]
        if repair:
            # least-squares change of the second difference p[k-1] - 2 p[k] + p[k+1] by the excess share:
            # p[k] moves by -2c, each neighbour by +c
            c = excess * off / 3.0
            p = p - 2 * c + np.roll(c, 1, 0) + np.roll(c, -1, 0)
        else:
            p = p - 0.5 * excess * off
        d, g = field(p)
        target = config.clearance
        if repair:
            floor = min(config.min_clearance, config.clearance)
            target = np.maximum(config.clearance - bilinear(relax, *field.indices(p)), floor)
        p = p + np.clip(target - d, 0, None)[:, None] * g
        if (it + 1) % config.resample_every == 0:
            p = resample_closed(p, config.ds)
    return p


def _start_near(p, anchor, ds):
    """The closed path p (M, 2) rolled to start at its point nearest anchor (2,), resampled at ds [m]."""
    k = int(np.argmin(np.hypot(*(p - anchor).T)))
    return resample_closed(np.roll(p, -k, 0), ds)


def smooth_closed_path(points, field, config=SmoothingConfig()):
    """Smooth a closed path (M, 2) [m] (not repeated at the end); returns (K, 2) at ~ds, from near points[0].

    After the band, repair rounds run while max |kappa| of the result > kappa_limit (see the module
    docstring); the result may still exceed it when repair_rounds run out: callers check."""
    config.validate()
    p = resample_closed(np.asarray(points, dtype=float)[:, :2], config.ds)
    anchor = p[0].copy()
    p = _band(p, field, config, config.iterations)
    slack = relax = None
    for done in range(config.repair_rounds + 1):
        out = _start_near(p, anchor, config.ds)
        over = np.abs(closed_curvature(out)[0]) > config.kappa_limit
        if not over.any() or done == config.repair_rounds:
            return out
        if slack is None:
            slack, relax = np.zeros(field.dist.shape), np.zeros(field.dist.shape)
        weight = field.stamp(out[over], config.repair_radius)
        slack = np.minimum(slack + config.repair_tension_step * weight, 1.0)
        relax = np.minimum(relax + config.repair_clearance_step * weight,
                           max(config.clearance - config.min_clearance, 0.0))
        p = _band(out, field, config, config.repair_iterations, slack, relax)


def path_report(points, field):
    """(max |kappa| [1/m], min clearance [m], length [m]) of a closed path (M, 2)."""
    kappa, _ = closed_curvature(points)
    d, _ = field(points)
    length = float(np.hypot(*np.diff(np.vstack([points, points[:1]]), axis=0).T).sum())
    return float(np.abs(kappa).max()), float(d.min()), length
