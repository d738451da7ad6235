"""Rasterising rectangles and thick polylines: which cells are covered, by the cell-centre rule."""
import numpy as np
import pytest

from project4.maps import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from project4.maps.drawing import Rect, blank_map, paint, polyline_mask, rectangle_mask


def unit_map(width=10, height=10, origin=(0.0, 0.0, 0.0)):
    return OccupancyMap(np.zeros((height, width), np.int8), 1.0, origin)


def cells(mask):
    """Covered cells as a sorted list of (i, j)."""
    j, i = np.nonzero(mask)
    return sorted(zip(i.tolist(), j.tolist()))


def test_axis_aligned_rectangle_covers_cells_whose_centre_is_inside():
    m = unit_map()
    mask = rectangle_mask(m, [Rect.from_bounds(2.0, 5.0, 1.0, 3.0)])
    assert cells(mask) == [(i, j) for i in (2, 3, 4) for j in (1, 2)]


def test_rectangle_edges_through_cell_centres_are_included():
    m = unit_map()
    mask = rectangle_mask(m, [Rect.from_bounds(2.5, 4.5, 6.5, 6.6)])
    assert cells(mask) == [(2, 6), (3, 6), (4, 6)]


def test_rotated_rectangle():
    m = unit_map()
    # a 45-degree square of diagonal 2.9 around the centre of cell (5, 5): covers the cross of 5 cells
    side = 2.9 / np.sqrt(2)
    mask = rectangle_mask(m, [Rect(5.5, 5.5, side, side, np.pi / 4)])
    assert cells(mask) == [(4, 5), (5, 4), (5, 5), (5, 6), (6, 5)]


def test_rectangle_partly_outside_the_map_is_clipped():
    m = unit_map(4, 3)
    mask = rectangle_mask(m, [Rect.from_bounds(-5.0, 1.0, -5.0, 100.0), Rect.from_bounds(20, 30, 20, 30)])
    assert cells(mask) == [(0, 0), (0, 1), (0, 2)]


def test_rectangle_on_a_rotated_map():
    # map turned by +90 deg: cell (i, j) centre at world (-(j + 0.5), i + 0.5)
    m = unit_map(4, 4, origin=(0.0, 0.0, np.pi / 2))
    mask = rectangle_mask(m, [Rect.from_bounds(-1.0, 0.0, 2.0, 4.0)])
    assert cells(mask) == [(2, 0), (3, 0)]


def test_bad_rectangles():
    with pytest.raises(ValueError, match='empty rectangle'):
        Rect.from_bounds(1.0, 1.0, 0.0, 2.0)
    with pytest.raises(ValueError, match='positive length'):
        rectangle_mask(unit_map(), [Rect(1, 1, -1, 1)])


def test_polyline_thickness_and_caps():
    m = unit_map()
    mask = polyline_mask(m, [(1.5, 5.5), (7.5, 5.5)], thickness=1.0)
    assert cells(mask) == [(i, 5) for i in range(1, 8)]
    # thickness 2.2: centres within 1.1 -> rows 4..6, and the caps reach (0, 5) and (8, 5) only
    mask = polyline_mask(m, [(1.5, 5.5), (7.5, 5.5)], thickness=2.2)
    assert cells(mask) == sorted([(i, j) for i in range(1, 8) for j in (4, 5, 6)] + [(0, 5), (8, 5)])


def test_closed_polyline_has_the_closing_segment():
    m = unit_map()
    square = [(1.5, 1.5), (6.5, 1.5), (6.5, 6.5), (1.5, 6.5)]
    open_mask = polyline_mask(m, square, thickness=1.0)
    closed_mask = polyline_mask(m, square, thickness=1.0, closed=True)
    assert (closed_mask & ~open_mask).sum() == 4  # cells (1, 2) .. (1, 5) of the left side
    assert cells(closed_mask & ~open_mask) == [(1, j) for j in range(2, 6)]
    assert closed_mask.sum() == 20  # the ring of a 6 x 6 square
    assert not closed_mask[3, 3]


def test_bad_polylines():
    with pytest.raises(ValueError, match='points'):
        polyline_mask(unit_map(), [(0, 0)], 1.0)
    with pytest.raises(ValueError, match='finite'):
        polyline_mask(unit_map(), [(0, 0), (np.nan, 1)], 1.0)
    with pytest.raises(ValueError, match='thickness'):
        polyline_mask(unit_map(), [(0, 0), (1, 1)], 0.0)


def test_blank_map_and_paint():
    m = blank_map(-1.0, 2.0, 3, 2, 0.5)
    assert m.data.shape == (2, 3) and (m.data == UNKNOWN).all()
    assert m.origin == (-1.0, 2.0, 0.0)
    mask = np.zeros((2, 3), bool)
    mask[1, 2] = True
    painted = paint(m, mask, OCCUPIED)
    assert painted.data[1, 2] == OCCUPIED and (painted.data[~mask] == UNKNOWN).all()
    assert (m.data == UNKNOWN).all()  # the original is untouched
    assert (paint(painted, ~mask, FREE).data[~mask] == FREE).all()
    with pytest.raises(ValueError, match='paint value'):
        paint(m, mask, 7)
