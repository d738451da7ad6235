"""One planar laser scan, as AMCL, the scan matcher and SLAM all take it.

The fields are those of sensor_msgs/LaserScan that the algorithms use: readings at bearings
angle_min + i angle_increment in the laser frame, the sensor's range limits and the stamp. Logs whose beams are
not evenly spaced keep their bearings explicitly (`LaserScan.from_angles`). Readings may be NaN or inf: each
consumer decides what a reading outside [range_min, range_max) means (ROS amcl: a max-range reading; the scan
matcher and SLAM: no return).
"""
import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

EVEN_SPACING_TOLERANCE = 1e-6   # [rad] largest bearing deviation from an even spacing still called even


@dataclass(frozen=True)
class LaserScan:
    """ranges (N,) float64 [m]; bearings angle_min + i angle_increment [rad] in the laser frame (or the explicit
    `bearings` of an unevenly spaced scan); range_min, range_max [m] the sensor's limits; stamp [s].

    Raises ValueError for ranges that are not 1-D, non-finite angles, or explicit bearings of another length.
    """
    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float = 0.0
    range_max: float = np.inf
    stamp: float = 0.0
    bearings: Optional[np.ndarray] = field(default=None, repr=False)

    def __post_init__(self):
        ranges = np.asarray(self.ranges, dtype=np.float64)
        if ranges.ndim != 1:
            raise ValueError(f'scan ranges must be 1-D, got shape {ranges.shape}')
        object.__setattr__(self, 'ranges', ranges)
        if not (np.isfinite(self.angle_min) and np.isfinite(self.angle_increment)):
            raise ValueError(f'scan angles not finite: angle_min {self.angle_min}, '
                             f'angle_increment {self.angle_increment}')
        if self.bearings is not None:
            bearings = np.asarray(self.bearings, dtype=np.float64)
            if bearings.shape != ranges.shape:
                raise ValueError(f'scan bearings {bearings.shape} and ranges {ranges.shape} differ in shape')
            if not np.all(np.isfinite(bearings)):
                raise ValueError('scan bearings not finite')
            object.__setattr__(self, 'bearings', bearings)

    @classmethod
    def from_angles(cls, ranges, angles, range_min=0.0, range_max=np.inf, stamp=0.0):
        """A scan from readings (N,) [m] at bearings (N,) [rad]; evenly spaced bearings become
        angle_min / angle_increment, others are kept as they are."""
        angles = np.asarray(angles, dtype=np.float64).ravel()
        if angles.size != np.size(ranges):
            raise ValueError(f'scan has {np.size(ranges)} ranges but {angles.size} angles')
        if angles.size == 0:
            return cls(ranges, 0.0, 0.0, range_min, range_max, stamp)
        increment = float((angles[-1] - angles[0]) / (angles.size - 1)) if angles.size > 1 else 0.0
        even = angles[0] + increment * np.arange(angles.size)
        explicit = None if np.all(np.abs(even - angles) <= EVEN_SPACING_TOLERANCE) else angles
        return cls(ranges, float(angles[0]), increment, range_min, range_max, stamp, explicit)

    @classmethod
    def of_log(cls, log, k):
        """Scan k of a recorded log: any log with times (K,) [s], ranges (K, N) [m], angles (N,) [rad],
        range_min and range_max [m] (the readers of project4.datasets, mapping.simulated_lap)."""
        return cls.from_angles(log.ranges[k], log.angles, log.range_min, log.range_max, float(log.times[k]))

    @property
    def angles(self) -> np.ndarray:
        """(N,) bearing of each reading [rad] in the laser frame."""
        if self.bearings is not None:
            return self.bearings
        return self.angle_min + self.angle_increment * np.arange(self.ranges.size)

    @property
    def evenly_spaced(self) -> bool:
        """Whether the bearings are angle_min + i angle_increment."""
        return self.bearings is None

    @property
    def angle_max(self) -> float:
        """Bearing of the last reading [rad]."""
        return float(self.angles[-1]) if self.ranges.size else float(self.angle_min)

    def stamped(self, stamp) -> 'LaserScan':
        """The same readings taken at stamp [s]."""
        return LaserScan(self.ranges, self.angle_min, self.angle_increment, self.range_min, self.range_max,
                         float(stamp), self.bearings)

    def upright(self) -> 'LaserScan':
        """The scan that an upright laser at the same (x, y, yaw) reports, for a laser mounted upside down (roll
        pi): the readings in reverse order, at the negated bearings."""
        ranges = self.ranges[::-1].copy()
        if self.bearings is not None:
            return LaserScan(ranges, -float(self.bearings[-1]), self.angle_increment, self.range_min,
                             self.range_max, self.stamp, -self.bearings[::-1])
        return LaserScan(ranges, -self.angle_max, self.angle_increment, self.range_min, self.range_max,
                         self.stamp)

    def __len__(self):
        return int(self.ranges.size)

    def with_ranges(self, ranges) -> 'LaserScan':
        """The same scan geometry and stamp with other readings (N,) [m]."""
        return LaserScan(ranges, self.angle_min, self.angle_increment, self.range_min, self.range_max, self.stamp,
                         self.bearings)


def scan_problem(n_ranges, angle_min, angle_max, angle_increment):
    """Why a sensor_msgs/LaserScan with n_ranges readings and these angles [rad] cannot be used, or None if it can.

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
