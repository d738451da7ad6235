"""The course's rotated map matrix: row i runs along world x, column j along world y.

The course's main node loads the map image (row 0 at the top), transposes it and flips it around the vertical
axis (OpenCV flip code 1). The result M has M[i, j] = image[rows - 1 - j, i], which is exactly the
OccupancyGrid layout transposed: M[i, j] = grid.data[j, i] (grid row 0 at the bottom). Cell (i, j) then has its
centre at world x = res * (i - map_origin_x), y = res * (j - map_origin_y), where

    map_origin_x = -origin_x / res - 0.5,    map_origin_y = -origin_y / res - 0.5

so the formula agrees with map_server's cell centres origin + (i + 0.5, j + 0.5) * res for any map (the course
hard-coded rows/2 - 0.5, right only for a map centred on the world origin). Only maps with origin yaw 0 are
supported (map_server's own maps; the course's too).
"""
from dataclasses import dataclass

import cv2
import numpy as np

from project4.maps import MapError, OccupancyMap


def rotate_image(image):
    """The course's rotation of a map image (row 0 at the top): transpose, then flip code 1. (W, H) array."""
    return cv2.flip(np.ascontiguousarray(np.asarray(image).T), 1)


@dataclass(frozen=True, eq=False)
class RotatedMap:
    """A map in the course's (i along x, j along y) layout.

    occupied: (nx, ny) bool, True for walls and unknown cells (nothing is known to be free there).
    values: (nx, ny) int8 OccupancyGrid values in the same layout.
    res: cell size [m]; map_origin_x, map_origin_y: the (fractional) index of world x = 0, y = 0.
    """

    values: np.ndarray
    occupied: np.ndarray
    res: float
    map_origin_x: float
    map_origin_y: float

    @classmethod
    def from_occupancy(cls, occupancy_map: OccupancyMap):
        """Rotate a map_server OccupancyMap (origin yaw must be 0)."""
        ox, oy, yaw = occupancy_map.origin
        if abs(yaw) > 1e-9:
            raise MapError(f'map origin yaw must be 0 for the rotated map, got {yaw!r}')
        res = occupancy_map.resolution
        values = np.ascontiguousarray(occupancy_map.data.T)
        occupied = np.ascontiguousarray((occupancy_map.occupied | occupancy_map.unknown).T)
        return cls(values, occupied, res, -ox / res - 0.5, -oy / res - 0.5)

    @property
    def shape(self):
        """(nx, ny): cells along x and along y."""
        return self.occupied.shape

    def index_to_world(self, i, j):
        """Cell indices (may be fractional) -> world (x, y) [m] of the cell centre."""
        return (self.res * (np.asarray(i, dtype=float) - self.map_origin_x),
                self.res * (np.asarray(j, dtype=float) - self.map_origin_y))

    def world_to_index(self, x, y):
        """World (x, y) [m] -> nearest integer cell indices (i, j); may lie outside the matrix."""
        i = np.rint(np.asarray(x, dtype=float) / self.res + self.map_origin_x).astype(np.int64)
        j = np.rint(np.asarray(y, dtype=float) / self.res + self.map_origin_y).astype(np.int64)
        return i, j

    def contains(self, i, j):
        """Whether integer indices (i, j) lie inside the matrix (elementwise)."""
        i = np.asarray(i)
        j = np.asarray(j)
        return (i >= 0) & (i < self.shape[0]) & (j >= 0) & (j < self.shape[1])

    def dilated(self, margin_px):
        """(nx, ny) bool: occupied cells grown by a square of side 2 * margin_px + 1 (the course's dilation)."""
        margin_px = int(margin_px)
        if margin_px <= 0:
            return self.occupied.copy()
        kernel = np.ones((2 * margin_px + 1, 2 * margin_px + 1), np.uint8)
        return cv2.dilate(self.occupied.astype(np.uint8), kernel, borderType=cv2.BORDER_CONSTANT,
                          borderValue=1).astype(bool)

    def extent(self):
        """(x_min, x_max, y_min, y_max) [m] of the cell centres."""
        x0, y0 = self.index_to_world(0, 0)
        x1, y1 = self.index_to_world(self.shape[0] - 1, self.shape[1] - 1)
        return float(x0), float(x1), float(y0), float(y1)
