"""Rasterise world geometry (rectangles, thick polylines) into occupancy grids.

A cell is covered by a shape when its centre lies inside the shape (closed boundary, with a tolerance of
1e-9 m so that edges placed exactly on cell centres behave the same on every platform). Each shape is
tested only on the cells of its bounding window, vectorized over those cells.
"""
from typing import NamedTuple

import numpy as np

from project4.maps.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap

_EPS = 1e-9  # [m] boundary tolerance


class Rect(NamedTuple):
    """An oriented rectangle: centre (cx, cy) [m], size along its own x (length) and y (width) [m], yaw [rad]."""
    cx: float
    cy: float
    length: float
    width: float
    yaw: float = 0.0

    @classmethod
    def from_bounds(cls, x_min, x_max, y_min, y_max):
        """Axis-aligned rectangle [x_min, x_max] x [y_min, y_max] [m]."""
        if not (x_max > x_min and y_max > y_min):
            raise ValueError(f'empty rectangle bounds x [{x_min}, {x_max}] y [{y_min}, {y_max}]')
        return cls(0.5 * (x_min + x_max), 0.5 * (y_min + y_max), x_max - x_min, y_max - y_min, 0.0)

    def corners(self):
        """(4, 2) corners [m], counterclockwise."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        hl, hw = 0.5 * self.length, 0.5 * self.width
        local = np.array([[-hl, -hw], [hl, -hw], [hl, hw], [-hl, hw]])
        return local @ np.array([[c, s], [-s, c]]) + (self.cx, self.cy)


def blank_map(x_min, y_min, width, height, resolution, fill=UNKNOWN):
    """An axis-aligned OccupancyMap of `width` x `height` cells with its lower-left corner at (x_min, y_min) [m]."""
    return OccupancyMap(np.full((int(height), int(width)), fill, dtype=np.int8), resolution, (x_min, y_min, 0.0))


def _window(occupancy_map, points, pad):
    """Index slices (rows, cols) of the cells whose centres may lie within `pad` [m] of the points' hull."""
    u, v = occupancy_map.world_to_map(points[:, 0], points[:, 1])
    p = pad / occupancy_map.resolution + 1.0
    i0 = max(int(np.floor(u.min() - p)), 0)
    i1 = min(int(np.ceil(u.max() + p)) + 1, occupancy_map.width)
    j0 = max(int(np.floor(v.min() - p)), 0)
    j1 = min(int(np.ceil(v.max() + p)) + 1, occupancy_map.height)
    return slice(j0, max(j0, j1)), slice(i0, max(i0, i1))


def _centres(occupancy_map, rows, cols):
    """World coordinates (x, y) [m] of the centres of the cells in a window, each (rows, cols)."""
    jj, ii = np.mgrid[rows, cols]
    return occupancy_map.cell_to_world(ii, jj)


def rectangle_mask(occupancy_map, rects):
    """(height, width) bool: cells whose centre lies in any of the rectangles (iterable of Rect)."""
    mask = np.zeros(occupancy_map.data.shape, dtype=bool)
    for rect in rects:
        rect = Rect(*rect)
        if not (rect.length > 0 and rect.width > 0):
            raise ValueError(f'rectangle needs positive length and width, got {rect}')
        rows, cols = _window(occupancy_map, rect.corners(), 0.0)
        if rows.start >= rows.stop or cols.start >= cols.stop:
            continue
        x, y = _centres(occupancy_map, rows, cols)
        c, s = np.cos(rect.yaw), np.sin(rect.yaw)
        dx, dy = x - rect.cx, y - rect.cy
        along = c * dx + s * dy
        across = -s * dx + c * dy
        mask[rows, cols] |= ((np.abs(along) <= 0.5 * rect.length + _EPS)
                             & (np.abs(across) <= 0.5 * rect.width + _EPS))
    return mask


def polyline_mask(occupancy_map, points, thickness, closed=False):
    """(height, width) bool: cells whose centre lies within thickness/2 [m] of the polyline (N, 2) [m].

    Segments have round caps, so consecutive segments join without gaps. `closed` adds the segment from
    the last point back to the first.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f'polyline needs an (N >= 2, 2) array of points, got shape {pts.shape}')
    if not np.isfinite(pts).all():
        raise ValueError('polyline points must be finite')
    if not thickness > 0:
        raise ValueError(f'polyline thickness must be positive, got {thickness!r}')
    if closed:
        pts = np.vstack([pts, pts[:1]])
    half = 0.5 * thickness
    mask = np.zeros(occupancy_map.data.shape, dtype=bool)
    for a, b in zip(pts[:-1], pts[1:]):
        rows, cols = _window(occupancy_map, np.stack([a, b]), half)
        if rows.start >= rows.stop or cols.start >= cols.stop:
            continue
        x, y = _centres(occupancy_map, rows, cols)
        d = b - a
        length2 = float(d @ d)
        t = np.zeros_like(x) if length2 == 0.0 else np.clip(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / length2, 0, 1)
        dist2 = (x - a[0] - t * d[0]) ** 2 + (y - a[1] - t * d[1]) ** 2
        mask[rows, cols] |= dist2 <= (half + _EPS) ** 2
    return mask


def paint(occupancy_map, mask, value):
    """A copy of the map with `value` (FREE, OCCUPIED or UNKNOWN) written into the cells of `mask`."""
    if value not in (FREE, OCCUPIED, UNKNOWN):
        raise ValueError(f'paint value must be FREE (0), OCCUPIED (100) or UNKNOWN (-1), got {value!r}')
    data = occupancy_map.data.copy()
    data[np.asarray(mask, dtype=bool)] = value
    return occupancy_map.with_data(data)
