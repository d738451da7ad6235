"""Selecting the beams of a scan that a laser model uses, as ROS amcl does (amcl_node.cpp, amcl_laser.cpp).

- Effective range limits: range_max = min(scan range_max, laser_max_range) when laser_max_range > 0;
  range_min = max(scan range_min, laser_min_range) when laser_min_range > 0.
- Readings <= range_min become max-range readings (amcl's rule).
- Every `step`-th beam is used, step = (n - 1) // (max_beams - 1) (at least 1), starting at beam 0,
  so 1081 beams with laser_max_beams 60 use 61 beams (amcl's integer arithmetic).
"""
import math
from typing import NamedTuple

import numpy as np


class Beams(NamedTuple):
    """The beams of one scan selected for a laser model.

    ranges: (B,) float64 [m]; NaN kept (models skip them); range_max marks max-range readings.
    bearings: (B,) float64 [rad] in the laser frame.
    range_max: effective maximum range [m].
    n_valid: number of readings in (range_min, range_max), the ones that carry information.
    """

    ranges: np.ndarray
    bearings: np.ndarray
    range_max: float

    @property
    def n_valid(self):
        r = self.ranges
        return int(np.count_nonzero(np.isfinite(r) & (r < self.range_max)))


def select_beams(ranges, angle_min, angle_increment, range_min, range_max, max_beams,
                 laser_min_range=-1.0, laser_max_range=-1.0):
    """Beams (see module doc) from a scan: ranges (n,) [m] with NaN/inf allowed, angles [rad] of the laser frame.

    Raises ValueError for an empty scan or non-finite angles.
    """
    r = np.asarray(ranges, dtype=np.float64).ravel()
    n = r.size
    if n == 0:
        raise ValueError('empty scan: no ranges')
    if not (np.isfinite(angle_min) and np.isfinite(angle_increment)):
        raise ValueError(f'scan angles not finite: angle_min {angle_min}, angle_increment {angle_increment}')
    rmax = float(range_max) if np.isfinite(range_max) and range_max > 0 else np.inf
    if laser_max_range > 0:
        rmax = min(rmax, float(laser_max_range))
    if not np.isfinite(rmax):
        rmax = float(laser_max_range) if laser_max_range > 0 else 30.0
    rmin = float(range_min) if np.isfinite(range_min) else 0.0
    if laser_min_range > 0:
        rmin = max(rmin, float(laser_min_range))
    step = max(1, (n - 1) // max(1, int(max_beams) - 1))
    idx = np.arange(0, n, step)
    sel = r[idx].copy()
    with np.errstate(invalid='ignore'):
        sel[sel <= rmin] = rmax
        sel[sel > rmax] = rmax          # inf and beyond-max readings are max-range readings
    bearings = float(angle_min) + float(angle_increment) * idx
    return Beams(sel, bearings.astype(np.float64), rmax)


def scan_problem(n_ranges, angle_min, angle_max, angle_increment):
    """Why a LaserScan with n_ranges readings and these angles [rad] cannot be used, or None if it can.

    Unusable: no readings, a non-finite angle, or a range count that differs by more than one from the
    count the angles span ((angle_max - angle_min) / angle_increment + 1; a zero increment spans nothing).
    """
    if n_ranges == 0:
        return 'empty scan'
    if not all(math.isfinite(a) for a in (angle_min, angle_max, angle_increment)):
        return (f'scan angles not finite (angle_min {angle_min}, angle_max {angle_max}, '
                f'angle_increment {angle_increment})')
    if angle_increment != 0.0:
        spanned = int(round((angle_max - angle_min) / angle_increment)) + 1
        if abs(spanned - n_ranges) > 1:
            return f'scan has {n_ranges} ranges but its angles span {spanned} beams'
    return None
