"""How well a SLAM map's walls agree with a true map's walls (both project4.maps.OccupancyMap, same frame).

found: the fraction of the true map's visible wall cells (occupied cells with a free 4-neighbour) that
have a wall cell of the SLAM map within `tolerance` cells (Chebyshev distance, on the true map's grid);
spurious-free: the fraction of the SLAM map's wall cells that lie within `tolerance` cells of a true
wall (occupied) cell. The SLAM map's cells are carried onto the true grid by their centres.
"""
from typing import NamedTuple

import numpy as np
from scipy import ndimage


class WallAgreement(NamedTuple):
    """found [0..1], precise [0..1], true wall cells, SLAM wall cells."""
    found: float
    precise: float
    n_true: int
    n_slam: int


def visible_walls(true_map):
    """(H, W) bool: occupied cells of true_map with a free 4-neighbour."""
    occ = true_map.occupied
    free = true_map.free
    near_free = ndimage.binary_dilation(free, structure=ndimage.generate_binary_structure(2, 1))
    return occ & near_free


def wall_agreement(slam_map, true_map, tolerance=1):
    """WallAgreement of slam_map against true_map (see the module docstring)."""
    jj, ii = np.nonzero(slam_map.occupied)
    x, y = slam_map.cell_to_world(ii, jj)
    ti, tj = true_map.world_to_cell(x, y)
    inside = true_map.contains(ti, tj)
    slam_on_true = np.zeros(true_map.data.shape, dtype=bool)
    slam_on_true[tj[inside], ti[inside]] = True
    box = np.ones((2 * tolerance + 1, 2 * tolerance + 1), dtype=bool)
    walls = visible_walls(true_map)
    found = ndimage.binary_dilation(slam_on_true, structure=box)[walls]
    near_true = ndimage.binary_dilation(true_map.occupied, structure=box)
    precise = np.zeros(len(ti), dtype=bool)
    precise[inside] = near_true[tj[inside], ti[inside]]
    return WallAgreement(float(found.mean()) if found.size else np.nan,
                         float(precise.mean()) if precise.size else np.nan, int(walls.sum()), int(len(ti)))
