"""Synthetic worlds and scans for the scan-matching tests (exact ray casts, seeded noise)."""
import numpy as np

from project4.geometry import compose
from project4.laser_scan import LaserScan
from project4.maps import OccupancyMap
from project4.sim.lidar import Lidar, LidarModel, RayCaster
from project4.testing import seeded_rng

RES = 0.05


def box_world(width, height, boxes=(), res=RES):
    """A walled rectangle [0, width] x [0, height] [m] (0.2 m walls) with free interior and solid boxes
    (x0, y0, x1, y1) [m]: a RayCaster."""
    nx, ny = int(round(width / res)), int(round(height / res))
    data = np.full((ny, nx), 100, dtype=np.int8)
    wall = int(round(0.2 / res))
    data[wall:ny - wall, wall:nx - wall] = 0
    for x0, y0, x1, y1 in boxes:
        data[int(round(y0 / res)):int(round(y1 / res)), int(round(x0 / res)):int(round(x1 / res))] = 100
    return RayCaster.from_map(OccupancyMap(data, res, (0.0, 0.0, 0.0)))



def make_scan(caster, laser_pose, rng=None, noise=0.0, beams=1081):
    """A LaserScan (float64 ranges, +inf = no return) from a laser at world pose laser_pose."""
    model = LidarModel(num_beams=beams, range_noise_std=noise)
    lidar = Lidar(caster, model)
    ranges = lidar.scan(laser_pose, rng or seeded_rng(0)).astype(np.float64)
    return LaserScan.from_angles(ranges, model.angles, model.range_min, model.range_max)


def base_scan(caster, base_pose, base_to_laser, rng=None, noise=0.0, beams=1081):
    """A LaserScan from the laser mounted at base_to_laser on a base at world pose base_pose."""
    return make_scan(caster, compose(base_pose, base_to_laser), rng, noise, beams)
