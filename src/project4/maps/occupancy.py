"""The occupancy grid shared by every part of project4 (same layout as nav_msgs/OccupancyGrid).

Cell (i, j) is column i (along the map's x axis) and row j (along its y axis); `data[j, i]` holds its
value: 0 free, 100 occupied, -1 unknown (1..99 only from map_server's `scale` mode). Row 0 is the bottom
of the map (y = origin y), as in OccupancyGrid, not the top as in the image file. The centre of cell
(i, j) is at origin + R(yaw) @ ((i + 0.5) * resolution, (j + 0.5) * resolution) in the world frame.
"""
from dataclasses import dataclass

import numpy as np

FREE = 0
OCCUPIED = 100
UNKNOWN = -1
OCCUPIED_MIN = 50  # a value at or above this counts as occupied [percent]


@dataclass(frozen=True, eq=False)
class OccupancyMap:
    """An occupancy grid in a world frame.

    data: (height, width) int8, OccupancyGrid values, row 0 at the bottom.
    resolution: cell size [m].
    origin: (x [m], y [m], yaw [rad]) of the lower-left corner of cell (0, 0) in the world frame.
    """

    data: np.ndarray
    resolution: float
    origin: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        data = np.asarray(self.data, dtype=np.int8)
        if data.ndim != 2 or data.size == 0:
            raise ValueError(f'occupancy data must be a non-empty 2-D array, got shape {data.shape}')
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f'resolution must be a positive number of metres, got {self.resolution!r}')
        origin = tuple(float(v) for v in self.origin)
        if len(origin) != 3:
            raise ValueError(f'origin must be (x, y, yaw), got {self.origin!r}')
        object.__setattr__(self, 'data', data)
        object.__setattr__(self, 'resolution', float(self.resolution))
        object.__setattr__(self, 'origin', origin)

    @property
    def height(self) -> int:
        """Number of rows (cells along y)."""
        return self.data.shape[0]

    @property
    def width(self) -> int:
        """Number of columns (cells along x)."""
        return self.data.shape[1]

    @property
    def occupied(self) -> np.ndarray:
        """(height, width) bool: cells that are walls."""
        return self.data >= OCCUPIED_MIN

    @property
    def free(self) -> np.ndarray:
        """(height, width) bool: cells known to be free."""
        return (self.data >= 0) & (self.data < OCCUPIED_MIN)

    @property
    def unknown(self) -> np.ndarray:
        """(height, width) bool: cells of unknown state."""
        return self.data < 0

    def world_to_map(self, x, y):
        """World coordinates [m] -> continuous map coordinates [cells] (cell (i, j) spans [i, i+1) x [j, j+1))."""
        ox, oy, yaw = self.origin
        dx = np.asarray(x, dtype=float) - ox
        dy = np.asarray(y, dtype=float) - oy
        c, s = np.cos(yaw), np.sin(yaw)
        return (c * dx + s * dy) / self.resolution, (-s * dx + c * dy) / self.resolution

    def world_to_cell(self, x, y):
        """World coordinates [m] -> integer cell indices (i, j); may lie outside the grid."""
        u, v = self.world_to_map(x, y)
        return np.floor(u).astype(np.int64), np.floor(v).astype(np.int64)

    def map_to_world(self, u, v):
        """Continuous map coordinates [cells] -> world coordinates [m]."""
        ox, oy, yaw = self.origin
        mx = np.asarray(u, dtype=float) * self.resolution
        my = np.asarray(v, dtype=float) * self.resolution
        c, s = np.cos(yaw), np.sin(yaw)
        return ox + c * mx - s * my, oy + s * mx + c * my

    def cell_to_world(self, i, j):
        """Centre of cell (i, j) in world coordinates [m]."""
        return self.map_to_world(np.asarray(i) + 0.5, np.asarray(j) + 0.5)

    def contains(self, i, j):
        """Whether cell indices (i, j) lie inside the grid (elementwise)."""
        i = np.asarray(i)
        j = np.asarray(j)
        return (i >= 0) & (i < self.width) & (j >= 0) & (j < self.height)

    def extent(self):
        """(x_min, x_max, y_min, y_max) [m] of the grid in map-aligned coordinates (yaw ignored)."""
        ox, oy, _ = self.origin
        return ox, ox + self.width * self.resolution, oy, oy + self.height * self.resolution

    def with_data(self, data):
        """The same geometry with other cell values."""
        return OccupancyMap(data, self.resolution, self.origin)
