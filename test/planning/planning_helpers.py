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


def stadium_track(radius=1.1, width=1.2, straight=6.0, res=0.05, gap=None):
    """A stadium circuit: two straights joined by two half circles of centre-line radius `radius` [m], the
    corridor `width` [m] wide (a hairpin at each end when radius ~ width). gap: a bump from the outer wall of
    the lower straight leaves this free width [m] (None: no bump). Start on the upper straight heading -x
    (counterclockwise). Returns (RotatedMap, OccupancyMap, start (3,))."""
    pad = radius + width / 2 + 0.5
    w, h = int(round((straight + 2 * pad) / res)), int(round(2 * pad / res))
    origin = (-straight / 2 - pad, -pad)
    jj, ii = np.mgrid[0:h, 0:w]
    x, y = origin[0] + (ii + 0.5) * res, origin[1] + (jj + 0.5) * res
    # distance to the segment between the two half circles' centres (-straight / 2, 0) .. (straight / 2, 0)
    d = np.hypot(x - np.clip(x, -straight / 2, straight / 2), y)
    free = np.abs(d - radius) <= width / 2
    if gap is not None:
        free &= ~((np.abs(x) < 0.4) & (y < -radius + width / 2 - gap))
    data = np.where(free, 0, 100).astype(np.int8)
    grid = OccupancyMap(data, res, (origin[0], origin[1], 0.0))
    return RotatedMap.from_occupancy(grid), grid, np.array([1.0, radius, np.pi])
