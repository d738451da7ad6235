"""Curvature-limited speed profile along a closed (or open) path, within a friction circle.

v(s) <= min(v_max, sqrt(a_lat_max / |kappa(s)|)); a forward pass limits acceleration
(v[k+1]^2 <= v[k]^2 + 2 a_x ds) and a backward pass braking (v[k]^2 <= v[k+1]^2 + 2 a_x ds). With
`friction_circle` the longitudinal limit a_x at a point is what the tires have left beside its lateral
acceleration a_y = v^2 |kappa|: min(a_accel (or a_decel), sqrt(a_lat_max^2 - a_y^2)), a friction circle of
radius a_lat_max (the g-g diagram of a minimum-time velocity profile: Heilmeier et al., "Minimum curvature
trajectory planning and control for an autonomous race car", Vehicle System Dynamics 58(10), 2020, sec. 4);
without it a_x is a_accel (a_decel) everywhere. A closed path is swept twice around so that the limits hold
across the seam.

The car's limits: the CAR_* constants are those of the simulated MIT racecar (sim/config.py's SimulatorConfig
defaults, modelled by sim/vehicle.py): top speed max_speed 5 m/s, motor ramp max_accel 4 m/s^2, brake ramp
max_decel 6 m/s^2, and each axle's tire force capped by Coulomb friction, tire_friction 0.9 x its load,
shared between drive and grip, so the whole car has a friction circle of radius 0.9 g (the load split and the
centre of mass put both axles at their limit together). CAR_LIMITS plans a point at exactly those limits: the
minimum-time reference of a line. PROFILE_MARGIN is the share of the grip and the braking a driven profile
plans with (MainConfig's defaults): what is left absorbs tracking and localization error, and lets the car
brake harder than planned when it is behind the profile. Top speed and the motor's acceleration need no
margin: driving at them costs time only.
"""
import math
from dataclasses import dataclass

import numpy as np

CAR_V_MAX = 5.0             # [m/s] top speed (SimulatorConfig.max_speed)
CAR_ACCEL = 4.0             # [m/s^2] motor ramp (SimulatorConfig.max_accel)
CAR_DECEL = 6.0             # [m/s^2] brake ramp (SimulatorConfig.max_decel)
CAR_GRIP = 0.9 * 9.81       # [m/s^2] friction circle radius (SimulatorConfig.tire_friction * gravity)
PROFILE_MARGIN = 0.8        # share of CAR_GRIP and CAR_DECEL a driven speed profile plans with


@dataclass(frozen=True)
class SpeedProfileConfig:
    """Limits [m/s, m/s^2]."""

    v_max: float = 4.5
    v_min: float = 0.5
    a_lat_max: float = 4.0
    a_accel: float = 3.0
    a_decel: float = 4.0
    friction_circle: bool = True   # the longitudinal limits shrink by the lateral acceleration in use (circle
    #                                of radius a_lat_max); False: independent limits

    def validate(self):
        for name in ('v_max', 'v_min', 'a_lat_max', 'a_accel', 'a_decel'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'{name} must be a positive number, got {value!r}')
        if self.v_min > self.v_max:
            raise ValueError(f'v_min ({self.v_min!r}) must not exceed v_max ({self.v_max!r})')


CAR_LIMITS = SpeedProfileConfig(v_max=CAR_V_MAX, a_lat_max=CAR_GRIP, a_accel=CAR_ACCEL, a_decel=CAR_DECEL)


def _longitudinal(v, kappa, a_long, config):
    """[m/s^2] the acceleration (or braking) left at speed v [m/s] on curvature |kappa| [1/m]."""
    if not config.friction_circle:
        return a_long
    a_lat = v * v * kappa
    return min(a_long, math.sqrt(max(config.a_lat_max ** 2 - a_lat * a_lat, 0.0)))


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
    v = v.tolist()      # scalar recurrences: O(M), on Python floats
    kap = kappa.tolist()
    ds = ds.tolist()
    for _ in range(sweeps):
        for k in range(n if closed else n - 1):
            j = (k + 1) % n
            a = _longitudinal(v[k], kap[k], config.a_accel, config)
            v[j] = min(v[j], math.sqrt(v[k] ** 2 + 2 * a * ds[k]))
    for _ in range(sweeps):
        for k in range(n - 1, -1 if closed else 0, -1):
            i = (k - 1) % n
            a = _longitudinal(v[k], kap[k], config.a_decel, config)
            v[i] = min(v[i], math.sqrt(v[k] ** 2 + 2 * a * ds[i]))
    return np.array(v)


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
