"""A planar robot log reduced to what localization replays need: scans with the odometry pose at each scan.

Both real-data readers (`cmu_wean`, `rosbag2_scans`) return a `LaserLog`, so a replay treats them alike.
"""
from dataclasses import dataclass

import numpy as np

from project4.datasets.errors import DatasetError


class LogFormatError(DatasetError):
    """A log file is unusable; the message names the file, the place (line, topic, message) and the value."""


@dataclass(frozen=True, eq=False)
class LaserLog:
    """K laser scans of N beams each, in time order, with the robot's odometry pose at each scan.

    times: (K,) float64 [s], increasing (not decreasing) scan times.
    odom_poses: (K, 3) float64: base frame pose (x [m], y [m], theta [rad]) in the odom frame at each scan.
    ranges: (K, N) float64 [m]; NaN/inf or values outside [range_min, range_max) are invalid readings.
    angle_min, angle_increment: beam k points at angle_min + k * angle_increment [rad] in the laser frame.
    range_min, range_max: the sensor's valid range [m].
    laser_pose: (3,) pose of the laser frame in the base frame (x [m], y [m], yaw [rad]).
    name: where the log came from (for messages and reports).
    """

    times: np.ndarray
    odom_poses: np.ndarray
    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    laser_pose: np.ndarray
    name: str = ''

    def __post_init__(self):
        times = np.asarray(self.times, dtype=np.float64)
        poses = np.asarray(self.odom_poses, dtype=np.float64)
        ranges = np.asarray(self.ranges, dtype=np.float64)
        laser_pose = np.asarray(self.laser_pose, dtype=np.float64)
        k = times.shape[0] if times.ndim == 1 else -1
        if times.ndim != 1 or poses.shape != (k, 3) or ranges.ndim != 2 or ranges.shape[0] != k:
            raise ValueError(f'{self.name}: expected times (K,), odom_poses (K, 3), ranges (K, N); got '
                             f'{times.shape}, {poses.shape}, {ranges.shape}')
        if laser_pose.shape != (3,):
            raise ValueError(f'{self.name}: laser_pose must be (x, y, yaw), got shape {laser_pose.shape}')
        if k > 1 and np.any(np.diff(times) < 0):
            bad = int(np.argmax(np.diff(times) < 0))
            raise ValueError(f'{self.name}: scan times go backwards at scan {bad + 1}: '
                             f'{times[bad]:.6f} -> {times[bad + 1]:.6f} s')
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(poses))):
            raise ValueError(f'{self.name}: scan times and odometry poses must be finite')
        for name, value in (('times', times), ('odom_poses', poses), ('ranges', ranges), ('laser_pose', laser_pose)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        for name in ('angle_min', 'angle_increment', 'range_min', 'range_max'):
            object.__setattr__(self, name, float(getattr(self, name)))

    def __len__(self):
        return self.times.shape[0]

    @property
    def beam_count(self) -> int:
        """N, the number of beams per scan."""
        return self.ranges.shape[1]

    @property
    def angles(self) -> np.ndarray:
        """(N,) beam angles [rad] in the laser frame."""
        return self.angle_min + self.angle_increment * np.arange(self.beam_count)

    @property
    def duration(self) -> float:
        """Log time [s] from the first to the last scan."""
        return float(self.times[-1] - self.times[0]) if len(self) else 0.0

    def travelled(self) -> np.ndarray:
        """(K,) odometry path length [m] from the first scan to each scan (0 at the first)."""
        steps = np.hypot(np.diff(self.odom_poses[:, 0]), np.diff(self.odom_poses[:, 1]))
        return np.concatenate([[0.0], np.cumsum(steps)])

    def valid_mask(self) -> np.ndarray:
        """(K, N) bool: finite readings within [range_min, range_max)."""
        with np.errstate(invalid='ignore'):
            return np.isfinite(self.ranges) & (self.ranges >= self.range_min) & (self.ranges < self.range_max)

    def take(self, index):
        """The scans picked by `index` (a slice, boolean mask or index array), as a LaserLog."""
        return LaserLog(self.times[index], self.odom_poses[index], self.ranges[index], self.angle_min,
                        self.angle_increment, self.range_min, self.range_max, self.laser_pose, self.name)

    def between(self, t_start=None, t_end=None):
        """The scans with t_start <= time - times[0] <= t_end (seconds from the log's first scan)."""
        rel = self.times - (self.times[0] if len(self) else 0.0)
        keep = np.ones(len(self), dtype=bool)
        if t_start is not None:
            keep &= rel >= t_start
        if t_end is not None:
            keep &= rel <= t_end
        return self.take(keep)
