"""Scoring a ground map against the floor texture: coverage region, colour error, lane lines within one cell."""
import math

import numpy as np

from project4.evaluation.ground_map_eval import amcl_pose_errors, driven_region, score_ground_map
from project4.maps.drawing import Rect, blank_map, paint, rectangle_mask
from project4.maps.floor_texture import FloorTexture, draw_floor_texture
from project4.maps.occupancy import FREE, OCCUPIED
from project4.testing import seeded_rng


def corridor():
    """A 10 m x 4 m room with a wall along its top edge, a lane line along y = 1."""
    grid = blank_map(0.0, 0.0, 200, 80, 0.05, fill=FREE)
    grid = paint(grid, rectangle_mask(grid, [Rect.from_bounds(0.0, 10.0, 3.5, 4.0)]), OCCUPIED)
    texture = draw_floor_texture(grid, [np.array([[0.5, 1.0], [9.5, 1.0]])])
    return grid, texture


def test_region_is_free_cells_within_the_radius_of_the_line():
    grid, _ = corridor()
    region = driven_region(grid, np.array([[1.0, 1.0], [9.0, 1.0]]), 1.0)
    # cell (i, j) centre at ((i + 0.5) 0.05, (j + 0.5) 0.05): row 39 at y = 1.975 is within 1 m, row 41 not
    assert region[39, 100] and not region[41, 100]
    assert region[20, 1]  # (0.075, 1.025): 0.93 m from the line's start
    assert not region[5, 0]  # (0.025, 0.275): 1.24 m from the line's start
    assert not region[grid.occupied].any()


def test_a_perfect_map_scores_full_and_a_shifted_one_does_not():
    grid, texture = corridor()
    line = np.array([[0.5, 1.0], [9.5, 1.0]])
    perfect = score_ground_map(texture, texture, grid, line, 3.0)
    assert perfect.coverage == 1.0 and perfect.colour_error == 0.0
    assert perfect.lane_precision == 1.0 and perfect.lane_recall == 1.0
    half = FloorTexture(texture.image, texture.resolution, texture.origin, texture.valid.copy())
    half.valid[:, 100:] = False
    assert abs(score_ground_map(half, texture, grid, line, 3.0).coverage - 0.5) < 0.02
    shifted = FloorTexture(texture.image, texture.resolution, (0.0, 0.15, 0.0))  # three cells up
    s = score_ground_map(shifted, texture, grid, line, 3.0)
    assert s.lane_precision < 0.1 and s.lane_recall < 0.1 and s.colour_error > 5.0


def test_amcl_like_errors_have_the_requested_spread():
    e = amcl_pose_errors(20000, 15.0, seeded_rng(6), position_rmse=0.02, yaw_rmse=math.radians(0.3),
                         correlation_time=0.2)
    assert abs(np.sqrt(np.mean(np.sum(e[:, :2] ** 2, axis=1))) / 0.02 - 1) < 0.1
    assert abs(np.sqrt(np.mean(e[:, 2] ** 2)) / math.radians(0.3) - 1) < 0.1
    lag1 = np.corrcoef(e[:-1, 0], e[1:, 0])[0, 1]
    assert abs(lag1 - math.exp(-1.0 / (15.0 * 0.2))) < 0.05
