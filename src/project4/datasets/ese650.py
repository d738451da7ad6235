"""UPenn ESE 650 SLAM project logs (four-wheel skid-steer robot): wheel encoders and IMU (.mat files).

Encoders<set>.mat holds a struct `Encoders` with `counts` (4, N) int16, ticks counted since the previous
reading in the order FR, FL, RR, RL (the counters reset at each ~40 Hz request), and `ts` (1, N) [s, Unix
time]. imu<set>.mat holds `vals` (6, M) and `ts` (1, M) [s]; in this copy the values are already physical:
rows 0-2 accelerometer x, y, z [g], rows 3-5 gyro x, y, z [rad/s] (z is the yaw rate).

The platform (from the course's platform_config.pdf as quoted in public solutions): wheel diameter 254 mm,
360 ticks per wheel revolution, left-right wheel centre distance 311 mm (inner) to 476 mm (outer), and an
effective (skid) separation of about 1.85 x their mean.
"""
from typing import NamedTuple

import numpy as np
import scipy.io

from project4.datasets.errors import DatasetError
from project4.mapping.dead_reckoning import travel_from_ticks

WHEEL_DIAMETER = 0.254          # [m]
TICKS_PER_REV = 360
WHEEL_SEPARATION = 0.5 * (0.311 + 0.476)   # [m] mean of the inner and outer wheel distances
SLIP_FACTOR = 1.85              # effective separation / WHEEL_SEPARATION, from public solutions
ENCODER_ORDER = ('FR', 'FL', 'RR', 'RL')


class Encoders(NamedTuple):
    """ESE650 encoder log: t (N,) [s] (from the first reading), counts (N, 4) int ticks per interval
    (FR, FL, RR, RL), t0 [s] the Unix time of the first reading."""
    t: np.ndarray
    counts: np.ndarray
    t0: float


class Imu(NamedTuple):
    """ESE650 IMU log: t (M,) [s] (from `t0`), acc (M, 3) [g], gyro (M, 3) [rad/s], t0 [s] Unix time of
    its first sample."""
    t: np.ndarray
    acc: np.ndarray
    gyro: np.ndarray
    t0: float


def _loadmat(path):
    try:
        return scipy.io.loadmat(str(path))
    except (OSError, ValueError, IndexError, scipy.io.matlab.MatReadError) as e:   # scipy: IndexError if truncated
        raise DatasetError(f'{path}: cannot read: {e}') from None


def _field(path, data, name):
    if name not in data:
        raise DatasetError(f'{path}: no field {name!r} (has {sorted(k for k in data if not k.startswith("__"))})')
    return data[name]


def load_encoders(path, t0=None):
    """Read Encoders<set>.mat. Times are relative to t0 [s, Unix] (default: the first reading)."""
    data = _loadmat(path)
    enc = _field(path, data, 'Encoders')
    try:
        counts = np.asarray(enc['counts'][0, 0], dtype=np.int64)
        ts = np.asarray(enc['ts'][0, 0], dtype=float).ravel()
    except (ValueError, IndexError, KeyError) as e:
        raise DatasetError(f'{path}: Encoders struct lacks counts/ts ({e})') from None
    if counts.ndim != 2 or counts.shape != (4, ts.size):
        raise DatasetError(f'{path}: Encoders.counts has shape {counts.shape}, expected (4, {ts.size})')
    if np.any(np.diff(ts) < 0):
        raise DatasetError(f'{path}: Encoders.ts goes backwards at index {int(np.argmax(np.diff(ts) < 0))}')
    t0 = float(ts[0]) if t0 is None else float(t0)
    return Encoders(ts - t0, counts.T.copy(), t0)


def load_imu(path, t0=None):
    """Read imu<set>.mat. Times are relative to t0 [s, Unix] (default: the first sample)."""
    data = _loadmat(path)
    vals = np.asarray(_field(path, data, 'vals'), dtype=float)
    ts = np.asarray(_field(path, data, 'ts'), dtype=float).ravel()
    if vals.shape != (6, ts.size):
        raise DatasetError(f'{path}: vals has shape {vals.shape}, expected (6, {ts.size})')
    if np.any(np.diff(ts) < 0):
        raise DatasetError(f'{path}: ts goes backwards at index {int(np.argmax(np.diff(ts) < 0))}')
    t0 = float(ts[0]) if t0 is None else float(t0)
    return Imu(ts - t0, vals[:3].T.copy(), vals[3:].T.copy(), t0)


def wheel_travel(encoders, wheel_diameter=WHEEL_DIAMETER, ticks_per_rev=TICKS_PER_REV):
    """(ds_left, ds_right) (N,) [m]: each side's travel per reading, the mean of its front and rear wheel.

    Step k is the motion between readings k-1 and k (the counter's interval ending at t[k])."""
    c = encoders.counts
    left = 0.5 * (c[:, 1] + c[:, 3])
    right = 0.5 * (c[:, 0] + c[:, 2])
    r = 0.5 * wheel_diameter
    return travel_from_ticks(left, ticks_per_rev, r), travel_from_ticks(right, ticks_per_rev, r)


def load_set(directory, number=20):
    """(Encoders, Imu) of set `number` in `directory`, both on the encoders' time origin."""
    enc = load_encoders(f'{directory}/Encoders{number}.mat')
    return enc, load_imu(f'{directory}/imu{number}.mat', t0=enc.t0)
