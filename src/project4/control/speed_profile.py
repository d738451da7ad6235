"""Curvature-limited speed profile along a closed (or open) path.

v(s) <= min(v_max, sqrt(a_lat_max / |kappa(s)|)); a forward pass limits acceleration
(v[k+1]^2 <= v[k]^2 + 2 a_accel ds) and a backward pass braking (v[k]^2 <= v[k+1]^2 + 2 a_decel ds).
A closed path is swept twice around so that the limits hold across the seam.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SpeedProfileConfig:
    """Limits [m/s, m/s^2]."""

    v_max: float = 4.5
    v_min: float = 0.5
    a_lat_max: float = 4.0
    a_accel: float = 3.0
    a_decel: float = 4.0

    def validate(self):
        for name in ('v_max', 'v_min', 'a_lat_max', 'a_accel', 'a_decel'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.v_min > self.v_max:
            raise ValueError(f'v_min ({self.v_min!r}) must not exceed v_max ({self.v_max!r})')


def speed_profile(kappa, ds, config=SpeedProfileConfig(), closed=True, v_start=None, v_end=None):
    """Speeds (M,) [m/s] at points with curvature kappa (M,) [1/m] spaced ds (scalar or (M,) [m], the
    distance from point k to k+1). v_start/v_end fix the first/last speed of an open path."""
    config.validate()
    kappa = np.abs(np.asarray(kappa, dtype=float))
    n = kappa.size
    ds = np.broadcast_to(np.asarray(ds, dtype=float), (n,))
    v = np.minimum(config.v_max, np.sqrt(config.a_lat_max / np.maximum(kappa, 1e-9)))
    v = np.maximum(v, config.v_min)
    if not closed:
        if v_start is not None:
            v[0] = min(v[0], v_start)
        if v_end is not None:
            v[-1] = min(v[-1], v_end)
    sweeps = 2 if closed else 1
    for _ in range(sweeps):
        for k in range(n if closed else n - 1):  # scalar recurrences: O(M) and short
            j = (k + 1) % n
            v[j] = min(v[j], np.sqrt(v[k] ** 2 + 2 * config.a_accel * ds[k]))
    for _ in range(sweeps):
        for k in range(n - 1, -1 if closed else 0, -1):
            i = (k - 1) % n
            v[i] = min(v[i], np.sqrt(v[k] ** 2 + 2 * config.a_decel * ds[i]))
    return v


def lap_time(path, config=SpeedProfileConfig(), ds=0.25):
    """Minimum time [s] of a flying lap of a point on the closed path (M, 2) [m] under the limits, and the
    path's length [m]. The path is resampled at ds and its curvature taken from central differences."""
    from project4.planning.polyline import closed_curvature, resample_closed
    pts = resample_closed(np.asarray(path, dtype=float)[:, :2], ds)
    kappa, _ = closed_curvature(pts)
    seg = np.hypot(*np.diff(np.vstack([pts, pts[:1]]), axis=0).T)
    v = speed_profile(kappa, seg, config, closed=True)
    v_next = np.roll(v, -1)
    return float(np.sum(2 * seg / (v + v_next))), float(seg.sum())
