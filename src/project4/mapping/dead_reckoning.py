"""Wheel-encoder (+ gyro) dead reckoning for a differential-drive axle, in the odom frame.

From the left/right wheel travel of one step (ds_l, ds_r) [m]:

    ds = (ds_r + ds_l) / 2,   dtheta = (ds_r - ds_l) / (c * B)

with B the wheel separation [m] and c >= 1 a slip factor (c * B is the effective separation of a skidding
axle: about 1.85 on the ESE650 four-wheel skid-steer robot, 1 on a car's rear axle). The pose then moves by

    dx = ds cos(theta + dtheta),   dy = ds sin(theta + dtheta)       ('end', as the course issue states it)

or along the mid heading theta + dtheta/2 ('midpoint'), or along the exact circular arc's chord
ds * sinc(dtheta/2) at theta + dtheta/2 ('arc'). Whole logs integrate with cumsum (no loop per sample).

With an IMU, the heading increments come from the gyro yaw rate (bias removed; the bias is estimated where
the wheels stand still) and only the distance from the wheels.

Poses are (x [m], y [m], theta [rad]) of base_link (the axle's midpoint) in odom; arrays of poses (N, 3).
"""
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from project4.geometry import wrap_angle


@dataclass(frozen=True)
class OdometryConfig:
    """Every parameter of the `odometry` node (dead reckoning from /wheel_encoders and /imu)."""
    wheel_radius: float = 0.05              # [m] (course car)
    wheel_separation: float = 0.2           # [m] B, the track between the left and right wheels
    slip_factor: float = 1.0                # c: dtheta = (ds_r - ds_l) / (c * B)
    use_imu: bool = False                   # heading from the gyro's yaw rate, distance from the wheels
    odom_frame: str = 'odom'            # frame of the published odometry
    base_frame: str = 'base_link'       # child frame of the published odometry
    publish_tf: bool = True                 # broadcast odom -> base_link
    left_wheel_joint: str = 'rear_left_wheel'  # JointState name of the left encoder wheel
    right_wheel_joint: str = 'rear_right_wheel'  # JointState name of the right encoder wheel
    integration: str = 'end'                # 'end' | 'midpoint' | 'arc' (see the module docstring)
    gyro_bias_time: float = 1.0             # [s] stationary time at the start averaged for the gyro bias
    gyro_bias_rate: float = 0.01            # weight of one stationary gyro sample in the running bias after that
    gyro_stationary_rate: float = 0.05      # [rad/s] after gyro_bias_time, a faster |rate - bias| is motion
    stationary_speed: float = 1e-3          # [m/s] wheel speed below which the car stands still
    imu_timeout: float = 0.5                # [s] no IMU sample for this long: heading from the wheels
    max_wheel_speed: float = 400.0          # [rad/s] a faster wheel-angle jump is a reset: the step is dropped
    position_wrap: float = 0.0              # [rad] period of the encoder counter as a wheel angle (0: no wrap)
    distance_noise: float = 0.02            # std of the travelled distance, per metre [1]
    heading_noise: float = 0.05             # std of the heading, per radian turned [1]
    heading_noise_per_metre: float = 0.01   # std of the heading, per metre travelled [rad/m]
    warn_period: float = 5.0                # [s] throttle of the node's warnings

    def validate(self):
        """Raise ValueError naming the first bad parameter."""
        positive = ('wheel_radius', 'wheel_separation', 'slip_factor', 'max_wheel_speed', 'imu_timeout',
                    'warn_period')
        for name in positive:
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f'{name} must be > 0, got {value!r}')
        for name in ('gyro_bias_time', 'gyro_stationary_rate', 'stationary_speed', 'position_wrap', 'distance_noise',
                     'heading_noise', 'heading_noise_per_metre'):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f'{name} must be >= 0, got {value!r}')
        if not 0.0 < self.gyro_bias_rate <= 1.0:
            raise ValueError(f'gyro_bias_rate must be in (0, 1], got {self.gyro_bias_rate!r}')
        if self.integration not in HEADING_RULES:
            raise ValueError(f'integration must be one of {sorted(HEADING_RULES)}, got {self.integration!r}')
        for name in ('odom_frame', 'base_frame', 'left_wheel_joint', 'right_wheel_joint'):
            if not getattr(self, name):
                raise ValueError(f'{name} must not be empty')
        if self.odom_frame == self.base_frame:
            raise ValueError(f'odom_frame and base_frame must differ, both are {self.odom_frame!r}')


# --- whole logs (vectorized) -------------------------------------------------------------------------------

def wheel_increments(ds_left, ds_right, wheel_separation, slip_factor=1.0):
    """Per-step wheel travel (N,) [m] -> (ds (N,) [m], dtheta (N,) [rad]) of the axle midpoint."""
    ds_left = np.asarray(ds_left, dtype=float)
    ds_right = np.asarray(ds_right, dtype=float)
    if ds_left.shape != ds_right.shape:
        raise ValueError(f'ds_left {ds_left.shape} and ds_right {ds_right.shape} differ in shape')
    return 0.5 * (ds_right + ds_left), (ds_right - ds_left) / (slip_factor * wheel_separation)


def _end_rule(theta_before, ds, dtheta):
    return theta_before + dtheta, ds


def _midpoint_rule(theta_before, ds, dtheta):
    return theta_before + 0.5 * dtheta, ds


def _arc_rule(theta_before, ds, dtheta):
    return theta_before + 0.5 * dtheta, ds * np.sinc(dtheta / (2.0 * np.pi))   # chord 2R sin(dtheta/2)


# integration rule -> f(heading before the step, ds, dtheta) = (direction of the step, its length)
HEADING_RULES = {'end': _end_rule, 'midpoint': _midpoint_rule, 'arc': _arc_rule}


def integrate(ds, dtheta, initial_pose=(0.0, 0.0, 0.0), integration='end'):
    """Chain step increments ds (N,) [m], dtheta (N,) [rad] into poses (N + 1, 3), the first initial_pose."""
    ds = np.asarray(ds, dtype=float).ravel()
    dtheta = np.asarray(dtheta, dtype=float).ravel()
    if ds.shape != dtheta.shape:
        raise ValueError(f'ds {ds.shape} and dtheta {dtheta.shape} differ in shape')
    if integration not in HEADING_RULES:
        raise ValueError(f'integration must be one of {sorted(HEADING_RULES)}, got {integration!r}')
    x0, y0, th0 = (float(v) for v in initial_pose)
    theta = th0 + np.concatenate([[0.0], np.cumsum(dtheta)])      # unwrapped heading after each step
    direction, length = HEADING_RULES[integration](theta[:-1], ds, dtheta)
    poses = np.empty((ds.size + 1, 3))
    poses[:, 0] = x0 + np.concatenate([[0.0], np.cumsum(length * np.cos(direction))])
    poses[:, 1] = y0 + np.concatenate([[0.0], np.cumsum(length * np.sin(direction))])
    poses[:, 2] = wrap_angle(theta)
    return poses


def dead_reckon(ds_left, ds_right, wheel_separation, slip_factor=1.0, initial_pose=(0.0, 0.0, 0.0),
                integration='end', dtheta=None):
    """Poses (N + 1, 3) from wheel travel (N,) [m]; `dtheta` (N,) [rad], if given (gyro), replaces the
    wheels' heading increments."""
    ds, dtheta_wheels = wheel_increments(ds_left, ds_right, wheel_separation, slip_factor)
    return integrate(ds, dtheta_wheels if dtheta is None else dtheta, initial_pose, integration)


def unwrap_counter(counts, period):
    """Cumulative counter readings (N,) that wrap every `period` counts -> continuous readings (N,) (float).

    Assumes fewer than period / 2 counts between two readings."""
    counts = np.asarray(counts, dtype=float)
    steps = np.diff(counts)
    steps = (steps + 0.5 * period) % period - 0.5 * period
    return counts[0] + np.concatenate([[0.0], np.cumsum(steps)])


def travel_from_ticks(ticks, ticks_per_rev, wheel_radius):
    """Encoder ticks (any shape) -> wheel travel [m]: ticks * 2 pi r / ticks_per_rev."""
    return np.asarray(ticks, dtype=float) * (2.0 * np.pi * wheel_radius / ticks_per_rev)


def path_length(poses):
    """Length [m] of the polyline through the poses' (x, y), (N, 3) or (N, 2)."""
    xy = np.asarray(poses, dtype=float)[:, :2]
    return float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))


# --- gyro --------------------------------------------------------------------------------------------------

def stationary_samples(t_samples, t_steps, ds_left, ds_right, speed=1e-3):
    """Boolean (M,): True where a sample time t_samples (M,) [s] falls in an encoder step that moved both
    wheels less than `speed` [m/s]. t_steps (N + 1,) [s] are the encoder times bounding the N steps."""
    t_steps = np.asarray(t_steps, dtype=float)
    dt = np.maximum(np.diff(t_steps), 1e-9)
    still = (np.abs(ds_left) <= speed * dt) & (np.abs(ds_right) <= speed * dt)
    k = np.searchsorted(t_steps, t_samples, side='right') - 1
    inside = (k >= 0) & (k < still.size)
    out = np.zeros(np.shape(t_samples), dtype=bool)
    out[inside] = still[k[inside]]
    return out


def estimate_gyro_bias(t_gyro, yaw_rate, stationary=None, start_time=1.0):
    """Gyro yaw-rate bias [rad/s]: the mean rate over the `stationary` samples (bool (M,)), else over the
    first `start_time` seconds. Raises ValueError when there is no sample to average."""
    t_gyro = np.asarray(t_gyro, dtype=float)
    yaw_rate = np.asarray(yaw_rate, dtype=float)
    mask = np.isfinite(yaw_rate)
    use = mask & stationary if stationary is not None and np.any(mask & stationary) \
        else mask & (t_gyro <= t_gyro[0] + start_time)
    if not np.any(use):
        raise ValueError('no gyro sample to estimate the bias from')
    return float(np.mean(yaw_rate[use]))


def gyro_heading(t_gyro, yaw_rate, t_out, bias=0.0):
    """Integrated yaw [rad] (trapezoid, starting at 0 at t_gyro[0]) of the rate (M,) [rad/s] minus `bias`,
    interpolated at the times t_out (K,) [s] (held constant outside the gyro's time span)."""
    t_gyro = np.asarray(t_gyro, dtype=float)
    rate = np.asarray(yaw_rate, dtype=float) - bias
    rate = np.where(np.isfinite(rate), rate, 0.0)
    yaw = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t_gyro))])
    return np.interp(t_out, t_gyro, yaw)


def gyro_heading_increments(t_gyro, yaw_rate, t_steps, bias=0.0):
    """Heading change [rad] (N,) over each encoder step between the times t_steps (N + 1,) [s]."""
    return np.diff(gyro_heading(t_gyro, yaw_rate, t_steps, bias))


# --- one message at a time (the node) ----------------------------------------------------------------------

class OdometryStep(NamedTuple):
    """The result of one DeadReckoner.update: `status` '' when the step was used, else why it was not."""
    pose: np.ndarray          # (3,) [m, m, rad] base_link in odom
    covariance: np.ndarray    # (3, 3) of (x, y, theta)
    linear_velocity: float    # [m/s] forward, base_link
    angular_velocity: float   # [rad/s]
    status: str


class GyroIntegrator:
    """Yaw [rad] integrated from gyro yaw-rate samples, less a bias estimated while the car stands still.

    `stationary` is the wheels' word: True (still), False (moving) or None (not known yet). The bias is the
    mean of the stationary samples within `gyro_bias_time` of the first one, then a running average (weight
    gyro_bias_rate) over later stationary samples. After that start, a sample whose |rate - bias| exceeds
    gyro_stationary_rate counts as motion even when the wheels say still (their flag lags by one encoder
    message). But once the wheels have been still for gyro_bias_time, a bias further than that from the
    mean rate of this still period is replaced by that mean (a bias learnt wrong, e.g. while the car turned
    at start-up, cannot stay). Stationary samples add no yaw."""

    def __init__(self, config):
        self.config = config
        self.reset()

    def reset(self):
        self.bias = 0.0
        self.yaw = 0.0            # [rad] integrated up to `t`
        self.t = None             # [s] time of the last sample
        self.rate = 0.0           # [rad/s] last bias-corrected rate
        self._t0 = None           # [s] first stationary sample
        self._n_start = 0
        self._still_since = None  # [s] start of the wheels' current still period ...
        self._still_sum = 0.0     # ... and the sum and count of its rates
        self._still_n = 0

    def add(self, t, yaw_rate, stationary):
        """One sample at time t [s]; returns '' or the reason it was dropped ('nan', 'time_backwards')."""
        if not (np.isfinite(t) and np.isfinite(yaw_rate)):
            return 'nan'
        if self.t is not None and t < self.t:
            self.t = t                      # restart the integration from here, yaw kept
            return 'time_backwards'
        cfg = self.config
        stationary = bool(stationary)
        if not stationary:
            self._still_since = None
        else:
            if self._still_since is None:
                self._still_since, self._still_sum, self._still_n = t, 0.0, 0
            self._still_sum += yaw_rate
            self._still_n += 1
        if self._t0 is None and stationary:
            self._t0 = t
        starting = self._t0 is not None and t - self._t0 <= cfg.gyro_bias_time
        agrees = abs(yaw_rate - self.bias) <= cfg.gyro_stationary_rate
        if stationary and not (starting or agrees) and t - self._still_since >= cfg.gyro_bias_time:
            mean = self._still_sum / self._still_n
            if abs(yaw_rate - mean) <= cfg.gyro_stationary_rate:
                self.bias, agrees = mean, True      # a whole still period puts the bias elsewhere
        stationary = stationary and (starting or agrees)
        if stationary:
            if starting:
                self._n_start += 1
                self.bias += (yaw_rate - self.bias) / self._n_start
            else:
                self.bias += cfg.gyro_bias_rate * (yaw_rate - self.bias)
        rate = 0.0 if stationary else yaw_rate - self.bias
        if self.t is not None:
            self.yaw += 0.5 * (rate + self.rate) * (t - self.t)
        self.t, self.rate = t, rate
        return ''

    def yaw_at(self, t):
        """Integrated yaw [rad] at time t, extrapolated from the last sample by at most imu_timeout."""
        if self.t is None:
            return self.yaw
        return self.yaw + self.rate * float(np.clip(t - self.t, 0.0, self.config.imu_timeout))

    def fresh(self, t):
        """True when the last sample is less than imu_timeout older than t."""
        return self.t is not None and abs(t - self.t) <= self.config.imu_timeout


class DeadReckoner:
    """Incremental dead reckoning from cumulative wheel angles [rad] (and optionally a gyro heading).

    update() never raises on bad input: it returns the unchanged pose with a `status` that says why."""

    def __init__(self, config, initial_pose=(0.0, 0.0, 0.0)):
        config.validate()
        self.config = config
        self.pose = np.asarray(initial_pose, dtype=float).copy()
        self.covariance = np.zeros((3, 3))
        self.linear_velocity = 0.0
        self.angular_velocity = 0.0
        self.stationary = None   # the wheels' word on standing still: None until a step was measured
        self._t = None
        self._angles = None
        self._gyro_yaw = None

    def _result(self, status):
        return OdometryStep(self.pose.copy(), self.covariance.copy(), self.linear_velocity,
                            self.angular_velocity, status)

    def _restart(self, t, angles, gyro_yaw):
        self._t, self._angles, self._gyro_yaw = t, angles, gyro_yaw

    def update(self, t, left_angle, right_angle, gyro_yaw=None):
        """Wheel angles [rad] (cumulative) at time t [s]; gyro_yaw [rad], the integrated gyro yaw at t, or None
        to take the heading from the wheels. Returns an OdometryStep."""
        cfg = self.config
        angles = np.array([left_angle, right_angle], dtype=float)
        if not (np.isfinite(t) and np.all(np.isfinite(angles))):
            return self._result('nan')
        if gyro_yaw is not None and not np.isfinite(gyro_yaw):
            gyro_yaw = None
        if self._t is None:
            self._restart(t, angles, gyro_yaw)
            return self._result('first')
        dt = t - self._t
        if dt < 0:
            self._restart(t, angles, gyro_yaw)
            return self._result('time_backwards')
        if dt == 0:
            return self._result('duplicate')
        dangles = angles - self._angles
        if cfg.position_wrap > 0:
            dangles = (dangles + 0.5 * cfg.position_wrap) % cfg.position_wrap - 0.5 * cfg.position_wrap
        if np.any(np.abs(dangles) > cfg.max_wheel_speed * dt + 1e-9):
            self._restart(t, angles, gyro_yaw)
            return self._result('jump')
        ds_l, ds_r = dangles * cfg.wheel_radius
        ds, dtheta = wheel_increments(ds_l, ds_r, cfg.wheel_separation, cfg.slip_factor)
        ds, dtheta = float(ds), float(dtheta)
        if gyro_yaw is not None and self._gyro_yaw is not None:
            dtheta = float(gyro_yaw - self._gyro_yaw)
        self._propagate_covariance(ds, dtheta)
        self.pose = integrate([ds], [dtheta], self.pose, cfg.integration)[1]
        self.linear_velocity, self.angular_velocity = ds / dt, dtheta / dt
        self.stationary = max(abs(ds_l), abs(ds_r)) <= cfg.stationary_speed * dt
        self._restart(t, angles, gyro_yaw)
        return self._result('')

    def _propagate_covariance(self, ds, dtheta):
        """P <- F P F^T + G Q G^T for the step (ds, dtheta) from the current pose."""
        cfg = self.config
        heading = self.pose[2] + 0.5 * dtheta
        c, s = np.cos(heading), np.sin(heading)
        f = np.array([[1.0, 0.0, -ds * s], [0.0, 1.0, ds * c], [0.0, 0.0, 1.0]])
        g = np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])
        sd = cfg.distance_noise * abs(ds)
        st = cfg.heading_noise * abs(dtheta) + cfg.heading_noise_per_metre * abs(ds)
        self.covariance = f @ self.covariance @ f.T + g @ np.diag([sd * sd, st * st]) @ g.T

    def twist_covariance(self):
        """(2, 2) covariance of (v [m/s], w [rad/s]) at the current speeds (std floored at 1e-3)."""
        cfg = self.config
        sv = cfg.distance_noise * abs(self.linear_velocity) + 1e-3
        sw = cfg.heading_noise * abs(self.angular_velocity) + cfg.heading_noise_per_metre * abs(
            self.linear_velocity) + 1e-3
        return np.diag([sv * sv, sw * sw])
