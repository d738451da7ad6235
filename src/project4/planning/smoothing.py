"""Smoothing a closed path under a clearance and a curvature limit (an elastic band on the clearance field).

The path is a closed polyline resampled at `ds` [m]. Each iteration moves every point by
    shorten * (p[k-1] - 2 p[k] + p[k+1])                       (curve shortening: pulls the loop taut)
  - bend * (p[k-2] - 4 p[k-1] + 6 p[k] - 4 p[k+1] + p[k+2])   (gradient of the squared curvature: spreads turns)
then projects the constraints: a point whose discrete curvature exceeds kappa_max is moved toward the
midpoint of its neighbours by the excess share, and a point closer than `clearance` to an obstacle is pushed
out along the gradient of the distance field. The result starts at the point nearest the input's point 0. The result is a taut,
minimum-curvature racing line inside the clearance corridor: on a circuit it is the shortcut-and-smooth of the
RRT's arcs. `ClearanceField` samples the distance transform bilinearly in the course's rotated layout.
"""
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from project4.planning.polyline import closed_curvature, resample_closed

PATH_CLEARANCE = 0.4  # [m] the car's smoothed-path clearance: the one default of MainConfig.path_clearance,
#                       WaypointConfig.path_clearance and SmoothingConfig.clearance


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
    kappa_max: float = 0.55    # [1/m] curvature limit (tan(max_alpha) / L = 0.62 for the course car)
    resample_every: int = 25

    def validate(self):
        for name in ('ds', 'clearance', 'kappa_max'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if not 0 <= self.shorten <= 0.5 or not 0 <= self.bend <= 1.0 / 16:
            raise ValueError(f'shorten must lie in [0, 0.5] and bend in [0, 1/16], got {self.shorten!r}, {self.bend!r}')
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


def smooth_closed_path(points, field, config=SmoothingConfig()):
    """Smooth a closed path (M, 2) [m] (not repeated at the end); returns (K, 2) at ~ds, from near points[0]."""
    config.validate()
    p = resample_closed(np.asarray(points, dtype=float)[:, :2], config.ds)
    anchor = p[0].copy()
    for it in range(config.iterations):
        prev1, next1 = np.roll(p, 1, 0), np.roll(p, -1, 0)
        prev2, next2 = np.roll(p, 2, 0), np.roll(p, -2, 0)
        lap = prev1 + next1 - 2 * p
        bil = prev2 - 4 * prev1 + 6 * p - 4 * next1 + next2
        p = p + config.shorten * lap - config.bend * bil
        # curvature limit: discrete kappa ~ 2 |p - mid| / h^2 with h the mean neighbour spacing
        mid = 0.5 * (np.roll(p, 1, 0) + np.roll(p, -1, 0))
        h = 0.5 * (np.hypot(*(p - np.roll(p, 1, 0)).T) + np.hypot(*(p - np.roll(p, -1, 0)).T))
        off = p - mid
        kappa = 2 * np.hypot(off[:, 0], off[:, 1]) / np.maximum(h, 1e-9) ** 2
        excess = np.clip(1 - config.kappa_max / np.maximum(kappa, 1e-12), 0, 1)
        p = p - 0.5 * excess[:, None] * off
        d, g = field(p)
        push = np.clip(config.clearance - d, 0, None)
        p = p + push[:, None] * g
        if (it + 1) % config.resample_every == 0:
            p = resample_closed(p, config.ds)
    # start the result at the point nearest the original start
    k = int(np.argmin(np.hypot(*(p - anchor).T)))
    return resample_closed(np.roll(p, -k, 0), config.ds)


def path_report(points, field):
    """(max |kappa| [1/m], min clearance [m], length [m]) of a closed path (M, 2)."""
    kappa, _ = closed_curvature(points)
    d, _ = field(points)
    length = float(np.hypot(*np.diff(np.vstack([points, points[:1]]), axis=0).T).sum())
    return float(np.abs(kappa).max()), float(d.min()), length
