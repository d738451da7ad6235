"""Above-floor obstacle points of a depth image as a planar laser scan in base_link.

As ROS's depthimage_to_laserscan (ros-perception/depthimage_to_laserscan) turns a band of image rows into a
LaserScan, but over every row: each obstacle point whose height above the floor plane lies in [min_height,
max_height] falls into the angular bin of its azimuth in base_link, and the bin keeps the nearest range.
So obstacles lower or higher than the lidar's plane are seen. Ranges are measured in base_link's xy plane
from its origin; a bin without a point reads +inf (REP 117's "nothing within range").
"""
from __future__ import annotations

import numpy as np

from project4.laser_scan import LaserScan

from .pinhole import PinholeCamera


def scan_angle_span(camera: PinholeCamera, base_from_optical: np.ndarray):
    """(min, max) azimuth [rad] in base_link of the image's left and right border rays through the row of
    the principal point: the field of view the scan covers."""
    rays = np.array([[(0.0 - camera.cx) / camera.fx, 0.0, 1.0],
                     [(camera.width - 1.0 - camera.cx) / camera.fx, 0.0, 1.0]])
    d = rays @ base_from_optical[:3, :3].T
    az = np.arctan2(d[:, 1], d[:, 0])
    return float(az.min()), float(az.max())


class DepthToScan:
    """Turns obstacle points into a LaserScan (in base_link, +inf: no obstacle) for one camera mount
    (base_from_optical: 4x4 base_link <- optical frame)."""

    def __init__(self, camera: PinholeCamera, base_from_optical: np.ndarray, angle_increment: float,
                 range_min: float, range_max: float, min_height: float, max_height: float):
        self.base_from_optical = np.asarray(base_from_optical, dtype=float)
        lo, hi = scan_angle_span(camera, self.base_from_optical)
        self.angle_increment = float(angle_increment)
        self.n_bins = int(np.floor((hi - lo) / self.angle_increment)) + 1
        self.angle_min = 0.5 * (lo + hi) - 0.5 * (self.n_bins - 1) * self.angle_increment
        self.range_min, self.range_max = float(range_min), float(range_max)
        self.min_height, self.max_height = float(min_height), float(max_height)

    def scan(self, points: np.ndarray, heights: np.ndarray, ground: np.ndarray | None = None) -> LaserScan:
        """points (H, W, 3) [m] in the optical frame (NaN invalid), heights (H, W) [m] above the floor
        plane, ground (H, W) bool pixels to leave out (the floor itself)."""
        with np.errstate(invalid='ignore'):
            keep = (heights >= self.min_height) & (heights <= self.max_height)
        if ground is not None:
            keep &= ~ground
        p = points[keep]
        r, t = self.base_from_optical[:3, :3], self.base_from_optical[:3, 3]
        x = p @ r[0] + t[0]
        y = p @ r[1] + t[1]
        rng = np.hypot(x, y)
        b = np.rint((np.arctan2(y, x) - self.angle_min) / self.angle_increment).astype(np.int64)
        ok = (rng >= self.range_min) & (rng <= self.range_max) & (b >= 0) & (b < self.n_bins)
        ranges = np.full(self.n_bins, np.inf)
        np.minimum.at(ranges, b[ok], rng[ok])
        return LaserScan(ranges, self.angle_min, self.angle_increment, self.range_min, self.range_max)
