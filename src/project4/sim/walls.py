"""The simulator's static walls: a map's occupied and unknown cells as few rectangles and boundary segments.

Everything that is not known to be free is a wall: occupied cells, unknown cells, and (with
`outside_is_wall`, the default) everything beyond the map's edge, so the car cannot leave the map and a
ray never escapes it. Two merged representations of that same wall set are built:

- `merge_rectangles(mask)`: a partition of the wall cells into disjoint axis-aligned rectangles (greedy
  row runs merged with identical runs of the rows above), used as Box2D box fixtures.
- `boundary_segments(mask)`: the boundary between wall and free cells as maximal axis-aligned segments,
  each with the unit normal pointing into free space, used by the ray caster (`project4.sim.lidar`).

Cell units: cell (i, j) spans [i, i+1) x [j, j+1) in map coordinates (`OccupancyMap.world_to_map`).
"""
import math
from dataclasses import dataclass

import numpy as np

from project4.maps.occupancy import OccupancyMap


def wall_mask(occupancy_map: OccupancyMap) -> np.ndarray:
    """(height, width) bool: cells that are walls (occupied or unknown), row 0 at the bottom."""
    return ~occupancy_map.free


def merge_rectangles(mask) -> np.ndarray:
    """Disjoint rectangles covering exactly the True cells of `mask` (height, width).

    Returns (K, 4) int64 rows (i0, j0, i1, j1): the rectangle spans cells i0 <= i < i1, j0 <= j < j1.
    Each row's runs of True are merged with the identical run of the rows above, which for maps made of
    walls and boxes gives few rectangles (a wall is one rectangle, not one per cell).
    """
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f'wall mask must be 2-D, got shape {mask.shape}')
    height = mask.shape[0]
    padded = np.zeros((height, mask.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    d = np.diff(padded, axis=1)
    start_rows, start_cols = np.nonzero(d == 1)
    _, end_cols = np.nonzero(d == -1)  # row-major order: starts and ends pair up
    bounds = np.searchsorted(start_rows, np.arange(height + 1))
    rects = []
    open_runs = {}  # (i0, i1) -> j0 of the rectangle still growing upwards
    for j in range(height + 1):
        if j < height:
            lo, hi = bounds[j], bounds[j + 1]
            runs = set(zip(start_cols[lo:hi].tolist(), end_cols[lo:hi].tolist()))
        else:
            runs = set()
        for run in [r for r in open_runs if r not in runs]:
            rects.append((run[0], open_runs.pop(run), run[1], j))
        for run in runs:
            open_runs.setdefault(run, j)
    return np.array(sorted(rects, key=lambda r: (r[1], r[0])), dtype=np.int64).reshape(-1, 4)


def _runs_2d(edges):
    """Runs of True along axis 1 of a 2-D bool array: (row, start, end) arrays, end exclusive."""
    padded = np.zeros((edges.shape[0], edges.shape[1] + 2), dtype=np.int8)
    padded[:, 1:-1] = edges
    d = np.diff(padded, axis=1)
    rows, starts = np.nonzero(d == 1)
    _, ends = np.nonzero(d == -1)
    return rows, starts, ends


def boundary_segments(mask, outside_is_wall=True):
    """Maximal axis-aligned segments between wall (True) and free cells of `mask` (height, width).

    Returns (a, b, normal): (M, 2) float64 endpoints and (M, 2) unit normals in cell units, the normal
    pointing from the wall into free space. With `outside_is_wall`, the map edge next to a free cell is a
    boundary too (the grid is surrounded by wall).
    """
    mask = np.asarray(mask, dtype=bool)
    if mask.ndim != 2:
        raise ValueError(f'wall mask must be 2-D, got shape {mask.shape}')
    p = np.pad(mask, 1, constant_values=bool(outside_is_wall))  # p[j + 1, i + 1] is cell (i, j)
    a_list, b_list, n_list = [], [], []
    # Horizontal edges at y = j (j = 0..H) between cell rows j-1 (below) and j (above), columns i = 0..W-1.
    below, above = p[:-1, 1:-1], p[1:, 1:-1]
    for edges, ny in ((above & ~below, -1.0), (below & ~above, 1.0)):  # wall above: normal points down
        rows, starts, ends = _runs_2d(edges)
        a_list.append(np.stack([starts, rows], axis=1))
        b_list.append(np.stack([ends, rows], axis=1))
        n_list.append(np.tile([0.0, ny], (len(rows), 1)))
    # Vertical edges at x = i (i = 0..W) between cell columns i-1 (left) and i (right), rows j = 0..H-1.
    left, right = p[1:-1, :-1].T, p[1:-1, 1:].T  # transposed: axis 0 is now i
    for edges, nx in ((right & ~left, -1.0), (left & ~right, 1.0)):
        cols, starts, ends = _runs_2d(edges)
        a_list.append(np.stack([cols, starts], axis=1))
        b_list.append(np.stack([cols, ends], axis=1))
        n_list.append(np.tile([nx, 0.0], (len(cols), 1)))
    a = np.concatenate(a_list).astype(np.float64).reshape(-1, 2)
    b = np.concatenate(b_list).astype(np.float64).reshape(-1, 2)
    n = np.concatenate(n_list).reshape(-1, 2)
    return a, b, n


@dataclass(frozen=True, eq=False)
class WallGeometry:
    """A map's walls in the world frame, ready for Box2D and the ray caster.

    rects: (K, 4) int64 (i0, j0, i1, j1) wall rectangles in cells (see `merge_rectangles`).
    seg_a, seg_b: (M, 2) float64 boundary segment endpoints [m], world frame.
    seg_normal: (M, 2) float64 unit normals into free space, world frame.
    mask: (height, width) bool wall cells; occupancy_map: the source map (cell <-> world transforms).
    outside_is_wall: whether everything beyond the grid counts as wall.
    """

    rects: np.ndarray
    seg_a: np.ndarray
    seg_b: np.ndarray
    seg_normal: np.ndarray
    mask: np.ndarray
    occupancy_map: OccupancyMap
    outside_is_wall: bool = True

    @classmethod
    def from_map(cls, occupancy_map: OccupancyMap, outside_is_wall=True):
        """Walls of `occupancy_map` (occupied + unknown cells, and outside the grid if `outside_is_wall`)."""
        mask = wall_mask(occupancy_map)
        rects = merge_rectangles(mask)
        a, b, n = boundary_segments(mask, outside_is_wall)
        ax, ay = occupancy_map.map_to_world(a[:, 0], a[:, 1])
        bx, by = occupancy_map.map_to_world(b[:, 0], b[:, 1])
        yaw = occupancy_map.origin[2]
        c, s = np.cos(yaw), np.sin(yaw)
        normal = np.stack([c * n[:, 0] - s * n[:, 1], s * n[:, 0] + c * n[:, 1]], axis=1)
        return cls(rects, np.stack([ax, ay], axis=1), np.stack([bx, by], axis=1), normal, mask,
                   occupancy_map, bool(outside_is_wall))

    def is_wall(self, x, y):
        """Whether world point(s) (x, y) [m] lie in a wall cell (or outside the grid, if that is wall)."""
        if isinstance(x, float) and isinstance(y, float):  # one point: the lidar's hot path
            m = self.occupancy_map
            ox, oy, yaw = m.origin
            dx, dy = x - ox, y - oy
            c, s = math.cos(yaw), math.sin(yaw)
            i = math.floor((c * dx + s * dy) / m.resolution)
            j = math.floor((-s * dx + c * dy) / m.resolution)
            h, w = self.mask.shape
            if 0 <= i < w and 0 <= j < h:
                return bool(self.mask[j, i])
            return self.outside_is_wall
        i, j = self.occupancy_map.world_to_cell(x, y)
        inside = self.occupancy_map.contains(i, j)
        h, w = self.mask.shape
        value = self.mask[np.clip(j, 0, h - 1), np.clip(i, 0, w - 1)]
        return np.where(inside, value, self.outside_is_wall)

    def world_rectangles(self):
        """(K, 5) float64 rows (cx, cy, half_x, half_y, angle): rectangle centres [m] in the world frame,
        half sizes [m] along the map axes, and the map's yaw [rad] (Box2D `SetAsBox` arguments)."""
        r = self.occupancy_map.resolution
        i0, j0, i1, j1 = self.rects.T.astype(np.float64)
        cx, cy = self.occupancy_map.map_to_world((i0 + i1) / 2.0, (j0 + j1) / 2.0)
        yaw = np.full(len(self.rects), self.occupancy_map.origin[2])
        return np.stack([cx, cy, (i1 - i0) * r / 2.0, (j1 - j0) * r / 2.0, yaw], axis=1).reshape(-1, 5)

    def border_rectangles(self, thickness=1.0):
        """(4, 5) rows as `world_rectangles`: walls of `thickness` [m] just outside the grid's four edges."""
        m = self.occupancy_map
        w, h, r = m.width, m.height, m.resolution
        t = thickness / r  # in cells
        boxes = [((w / 2.0, -t / 2.0), (w / 2.0 + t, t / 2.0)), ((w / 2.0, h + t / 2.0), (w / 2.0 + t, t / 2.0)),
                 ((-t / 2.0, h / 2.0), (t / 2.0, h / 2.0 + t)), ((w + t / 2.0, h / 2.0), (t / 2.0, h / 2.0 + t))]
        out = []
        for (u, v), (hu, hv) in boxes:
            cx, cy = m.map_to_world(u, v)
            out.append((float(cx), float(cy), hu * r, hv * r, m.origin[2]))
        return np.array(out)
