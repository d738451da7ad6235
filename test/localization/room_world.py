"""A small asymmetric synthetic room and a scan simulator on it (the localization tests' world)."""
import numpy as np

from project4.laser_scan import LaserScan
from project4.maps import OccupancyMap
from project4.localization.raycast import GridRayCaster


def room_map(res=0.05):
    """An 8 m x 6 m room (origin (-1, -2)) with walls and three boxes: no symmetry."""
    w, h = int(8 / res), int(6 / res)
    data = np.zeros((h, w), dtype=np.int8)
    data[:2, :] = data[-2:, :] = 100
    data[:, :2] = data[:, -2:] = 100

    def box(x0, x1, y0, y1):   # world coordinates [m]
        data[int(round((y0 + 2) / res)):int(round((y1 + 2) / res)),
             int(round((x0 + 1) / res)):int(round((x1 + 1) / res))] = 100
    box(1.0, 1.6, 1.0, 1.3)
    box(5.0, 5.4, 2.5, 4.0)
    box(3.0, 3.3, 3.0, 4.0)
    return OccupancyMap(data, res, (-1.0, -2.0, 0.0))


class ScanSim:
    """Scans of `beams` beams over +-135 deg, 10 m, laser at `laser_pose` in base, Gaussian noise."""

    def __init__(self, occ, beams=181, noise=0.01, laser_pose=(0.2, 0.0, 0.0)):
        self.caster = GridRayCaster(occ)
        self.angle_min = -np.deg2rad(135.0)
        self.angle_increment = np.deg2rad(270.0) / (beams - 1)
        self.angles = self.angle_min + self.angle_increment * np.arange(beams)
        self.noise = noise
        self.range_max = 10.0
        self.laser_pose = np.asarray(laser_pose, dtype=float)

    def scan(self, pose, rng):
        x, y, t = pose
        lp = self.laser_pose
        lx = x + np.cos(t) * lp[0] - np.sin(t) * lp[1]
        ly = y + np.sin(t) * lp[0] + np.cos(t) * lp[1]
        r = self.caster.cast(lx, ly, t + lp[2] + self.angles, self.range_max)
        r = r + self.noise * rng.standard_normal(r.shape)
        r[r >= self.range_max] = np.inf
        return r

    def update(self, amcl, odom, pose, rng):
        return amcl.update(odom, self.laser_scan(self.scan(pose, rng)), self.laser_pose)

    def laser_scan(self, ranges):
        """LaserScan of ranges (N,) [m] taken with this simulator's beams (range_min 0.05 m)."""
        return LaserScan(ranges, self.angle_min, self.angle_increment, 0.05, self.range_max)

