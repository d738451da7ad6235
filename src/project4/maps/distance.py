"""Euclidean distance from every cell to the nearest obstacle cell, computed once per map."""
import numpy as np
from scipy import ndimage


def distance_to_obstacles(occupancy_map, unknown_is_obstacle=False, max_distance=None):
    """(height, width) float64: distance [m] from each cell centre to the nearest occupied cell centre.

    Occupied cells hold 0. With `unknown_is_obstacle`, unknown cells count as obstacles too. A map with
    no obstacle gets `max_distance` (or +inf) everywhere; `max_distance` also caps the result.
    """
    obstacles = occupancy_map.occupied | (occupancy_map.unknown if unknown_is_obstacle else False)
    if not obstacles.any():
        return np.full(obstacles.shape, np.inf if max_distance is None else float(max_distance))
    dist = ndimage.distance_transform_edt(~obstacles) * occupancy_map.resolution
    if max_distance is not None:
        np.minimum(dist, max_distance, out=dist)
    return dist
