"""Helpers for the planning tests: synthetic circuits drawn in numpy and loop geometry (no tests here)."""
import numpy as np

from project4.maps import OccupancyMap
from project4.planning.map_rotation import RotatedMap


def ring_track(res=0.05, origin=(3.0, -2.0), outer=(12.0, 8.0), inner=(7.0, 3.0), box=None, inner_wall=None):
    """A rectangular circuit (outer, inner sizes [m]) in a non-square map with a non-zero origin.

    box: (x0, y0, x1, y1) [m, map-relative] obstacle in the corridor; inner_wall likewise, joined to the island.
    Returns (RotatedMap, OccupancyMap)."""
    w, h = int(outer[0] / res) + 20, int(outer[1] / res) + 20
    data = np.full((h, w), 100, np.int8)
    ox, oy = 10, 10
    data[oy:oy + int(outer[1] / res), ox:ox + int(outer[0] / res)] = 0
    ix0 = ox + int((outer[0] - inner[0]) / 2 / res)
    iy0 = oy + int((outer[1] - inner[1]) / 2 / res)
    data[iy0:iy0 + int(inner[1] / res), ix0:ix0 + int(inner[0] / res)] = 100
    for rect in (box, inner_wall):
        if rect is not None:
            x0, y0, x1, y1 = (int(v / res) for v in rect)
            data[oy + y0:oy + y1, ox + x0:ox + x1] = 100
    grid = OccupancyMap(data, res, (origin[0], origin[1], 0.0))
    return RotatedMap.from_occupancy(grid), grid



def signed_area(loop):
    """Shoelace area of a closed polygon (M, 2): positive counterclockwise."""
    x, y = loop[:, 0], loop[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def winds_around(loop, point):
    """Whether the closed polygon winds (non-zero) around point."""
    d = loop - np.asarray(point)
    ang = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(np.append(ang, ang[0]))
    turn = (turn + np.pi) % (2 * np.pi) - np.pi
    return abs(turn.sum()) > np.pi
