"""Motion between two scan times from asynchronous IMU and wheel-odometry messages (for the prediction).

Both buffers keep a bounded history of time-stamped samples and answer "what happened between t0 and
t1" [s], or None when the samples do not cover the interval (the odometry then predicts without them).
"""
from collections import deque

import numpy as np

from project4.geometry import relative, wrap_angle


class YawRateBuffer:
    """Gyro yaw rates (angular_velocity.z [rad/s]) -> yaw increment [rad] between two times.

    max_age [s]: samples older than this before the newest are dropped; max_gap [s]: the interval must
    be covered by samples no farther apart than this (and reach within max_gap of both ends).
    """

    def __init__(self, max_age=2.0, max_gap=0.1, maxlen=2000):
        self.max_age, self.max_gap = float(max_age), float(max_gap)
        self._t = deque(maxlen=maxlen)
        self._w = deque(maxlen=maxlen)

    def add(self, stamp, yaw_rate):
        """Add one sample; returns '' or why it was dropped ('nan', 'time_backwards' (history cleared))."""
        stamp, yaw_rate = float(stamp), float(yaw_rate)
        if not (np.isfinite(stamp) and np.isfinite(yaw_rate)):
            return 'nan'
        if self._t and stamp < self._t[-1]:
            self.clear()
            self._t.append(stamp)
            self._w.append(yaw_rate)
            return 'time_backwards'
        self._t.append(stamp)
        self._w.append(yaw_rate)
        while self._t and self._t[0] < stamp - self.max_age:
            self._t.popleft()
            self._w.popleft()
        return ''

    def clear(self):
        self._t.clear()
        self._w.clear()

    def yaw_delta(self, t0, t1):
        """Integral of the yaw rate over [t0, t1] (trapezoid on the samples, held flat at the ends), or None."""
        if not self._t or t1 <= t0:
            return None
        t = np.fromiter(self._t, float)
        w = np.fromiter(self._w, float)
        if t[0] > t0 + self.max_gap or t[-1] < t1 - self.max_gap:
            return None
        inside = (t > t0) & (t < t1)
        knots = np.concatenate([[t0], t[inside], [t1]])
        if np.max(np.diff(knots)) > self.max_gap:
            return None
        rates = np.interp(knots, t, w)
        return float(np.sum(0.5 * (rates[1:] + rates[:-1]) * np.diff(knots)))


class PoseBuffer:
    """Wheel-odometry poses (x, y, theta) in their own odom frame -> base motion between two times.

    The motion is relative(pose(t0), pose(t1)), in the base frame at t0; poses are interpolated linearly
    (yaw unwrapped). max_gap [s]: the nearest samples around each time must be closer than this.
    """

    def __init__(self, max_age=2.0, max_gap=0.2, maxlen=1000):
        self.max_age, self.max_gap = float(max_age), float(max_gap)
        self._t = deque(maxlen=maxlen)
        self._p = deque(maxlen=maxlen)

    def add(self, stamp, pose):
        """Add one sample; returns '' or why it was dropped ('nan', 'time_backwards' (history cleared))."""
        stamp = float(stamp)
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not (np.isfinite(stamp) and np.all(np.isfinite(pose))):
            return 'nan'
        status = ''
        if self._t and stamp < self._t[-1]:
            self.clear()
            status = 'time_backwards'
        self._t.append(stamp)
        self._p.append(pose)
        while self._t and self._t[0] < stamp - self.max_age:
            self._t.popleft()
            self._p.popleft()
        return status

    def clear(self):
        self._t.clear()
        self._p.clear()

    def pose_at(self, stamp):
        """Interpolated pose (3,) at `stamp` [s], or None when not bracketed closely enough."""
        if not self._t:
            return None
        t = np.fromiter(self._t, float)
        if len(t) == 1:
            return self._p[0].copy() if abs(t[0] - stamp) <= self.max_gap else None
        k = int(np.searchsorted(t, stamp))
        lo, hi = max(min(k - 1, len(t) - 2), 0), max(min(k, len(t) - 1), 1)
        if stamp < t[lo] - self.max_gap or stamp > t[hi] + self.max_gap or t[hi] - t[lo] > self.max_gap:
            return None
        a, b = self._p[lo], self._p[hi]
        f = 0.0 if t[hi] == t[lo] else min(max((stamp - t[lo]) / (t[hi] - t[lo]), 0.0), 1.0)  # held at the ends
        dyaw = wrap_angle(b[2] - a[2])
        return np.array([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), wrap_angle(a[2] + f * dyaw)])

    def delta(self, t0, t1):
        """Base motion (3,) from t0 to t1 in the base frame at t0, or None."""
        a, b = self.pose_at(t0), self.pose_at(t1)
        if a is None or b is None:
            return None
        return relative(a, b)
