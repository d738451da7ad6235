"""The course's Project 4 world (SNU Intelligent Systems `project4` world file) as geometry, and its map.

A rectangular loop around a central 5 m x 20.8 m island: walls 0.2 m thick, outer walls centred on
x = +-4.5 and y = +-13.4, inner walls centred on x = +-2.5 and y = +-10.4, six 0.3 x 1.0 m boxes narrowing
the side corridors and two 1.0 x 0.3 m boxes in the end straights (see ../shared/data/course/README.md).
All coordinates are in the `map` frame [m]. The map drawn here has the course SLAM map's geometry:
179 x 540 cells of 0.05 m with origin (-4.5, -13.5, 0).
"""
import numpy as np

from project4.maps.drawing import Rect, blank_map, paint, rectangle_mask
from project4.maps.occupancy import FREE, OCCUPIED

WALL_THICKNESS = 0.2  # [m]
RESOLUTION = 0.05  # [m/cell]
ORIGIN = (-4.5, -13.5, 0.0)  # lower-left corner of the course map [m, m, rad]
SIZE = (179, 540)  # (width, height) [cells]

COURSE_START = (-3.5, 12.0, 0.0)  # spawn and start pose (x [m], y [m], yaw [rad]); the car drives clockwise


def _wall_x(x, y_min, y_max):
    """A wall along y centred on x = x."""
    return Rect.from_bounds(x - WALL_THICKNESS / 2, x + WALL_THICKNESS / 2, y_min, y_max)


def _wall_y(y, x_min, x_max):
    """A wall along x centred on y = y."""
    return Rect.from_bounds(x_min, x_max, y - WALL_THICKNESS / 2, y + WALL_THICKNESS / 2)


# Walls as rectangles (name -> Rect). The outer ones run to the map's edge.
WALLS = {
    'outer_left': _wall_x(-4.5, -13.5, 13.5),
    'outer_right': _wall_x(4.5, -13.5, 13.5),
    'outer_top': _wall_y(13.4, -4.6, 4.6),
    'outer_bottom': _wall_y(-13.4, -4.6, 4.6),
    'inner_left': _wall_x(-2.5, -10.5, 10.5),
    'inner_right': _wall_x(2.5, -10.5, 10.5),
    'inner_top': _wall_y(10.4, -2.6, 2.6),
    'inner_bottom': _wall_y(-10.4, -2.6, 2.6),
}

# Boxes: 0.3 m (x) by 1.0 m (y) in the side corridors, 1.0 m (x) by 0.3 m (y) in the end straights.
BOXES = {
    'box_inner_left_south': Rect(-2.75, -7.84, 0.3, 1.0),
    'box_inner_left_north': Rect(-2.75, 7.41, 0.3, 1.0),
    'box_inner_right_south': Rect(2.75, -8.09, 0.3, 1.0),
    'box_inner_right_middle': Rect(2.75, -1.62, 0.3, 1.0),
    'box_outer_left': Rect(-4.25, -1.53, 0.3, 1.0),
    'box_outer_right': Rect(4.25, 5.64, 0.3, 1.0),
    'box_top_wall': Rect(0.19, 13.15, 1.0, 0.3),
    'box_bottom_free': Rect(0.28, -12.15, 1.0, 0.3),
}

# The inside of the island, unreachable; drawn occupied as in the course's SLAM map (its value 85).
ISLAND = Rect.from_bounds(-2.4, 2.4, -10.3, 10.3)

# Corners of the centre line, clockwise from the top-left, with their fillet radii [m]. The line runs
# midway between the side walls (x = +-3.5, 0.6 m from every box) and along y = 12.0 at the top; at the
# bottom it passes the free-standing box on its open (north) side, at y = -11.3.
_CENTERLINE_CORNERS = np.array([[-3.5, 12.0], [3.5, 12.0], [3.5, -11.3], [-3.5, -11.3]])
_CENTERLINE_RADII = np.array([0.6, 1.0, 1.0, 1.0])


def obstacles(fill_island=True):
    """Every obstacle rectangle of the world (walls, boxes and, with fill_island, the island's inside)."""
    rects = list(WALLS.values()) + list(BOXES.values())
    return rects + [ISLAND] if fill_island else rects


def course_map(fill_island=True):
    """The course track as an OccupancyMap (179 x 540, 0.05 m, origin (-4.5, -13.5, 0)): free or occupied only."""
    grid = blank_map(ORIGIN[0], ORIGIN[1], SIZE[0], SIZE[1], RESOLUTION, fill=FREE)
    return paint(grid, rectangle_mask(grid, obstacles(fill_island)), OCCUPIED)


def rounded_loop(corners, radii, spacing):
    """A closed polyline through a polygon's corners with each corner replaced by a circular fillet.

    corners: (K, 2) [m] in driving order; radii: (K,) fillet radii [m] (0 keeps a sharp corner);
    spacing: distance between returned points [m]. Returns (N, 2) points evenly spaced along the loop,
    starting where the first corner's fillet begins, without repeating the first point at the end.
    """
    corners = np.asarray(corners, dtype=float)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(corners),))
    if not spacing > 0:
        raise ValueError(f'spacing must be positive [m], got {spacing!r}')
    pieces = []
    for k, (v, r) in enumerate(zip(corners, radii)):
        d_in = v - corners[k - 1]
        d_out = corners[(k + 1) % len(corners)] - v
        d_in, d_out = d_in / np.linalg.norm(d_in), d_out / np.linalg.norm(d_out)
        cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        turn = np.arctan2(cross, d_in @ d_out)
        if r <= 0 or abs(turn) < 1e-9:
            pieces.append(v[None])
            continue
        t = r * np.tan(abs(turn) / 2)
        start = v - d_in * t
        side = np.sign(cross)
        centre = start + side * r * np.array([-d_in[1], d_in[0]])
        a0 = np.arctan2(start[1] - centre[1], start[0] - centre[0])
        a = a0 + turn * np.linspace(0.0, 1.0, max(int(np.ceil(abs(turn) * r / (spacing / 4))), 2))
        pieces.append(centre + r * np.stack([np.cos(a), np.sin(a)], axis=1))
    dense = np.vstack(pieces)
    dense = np.vstack([dense, dense[:1]])  # close the loop
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(round(s[-1] / spacing)), 3)
    s_new = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.stack([np.interp(s_new, s, dense[:, 0]), np.interp(s_new, s, dense[:, 1])], axis=1)


def centerline(spacing=0.1):
    """The closed clockwise centre line of the loop: (N, 2) points [m] in the map frame, `spacing` [m] apart.

    It keeps at least 0.6 m from every wall and box, and starts at its point nearest COURSE_START
    (0.25 m from it: the start pose sits in the top-left corner, where the line is filleted). The first
    point is not repeated at the end. Length about 59.1 m.
    """
    loop = rounded_loop(_CENTERLINE_CORNERS, _CENTERLINE_RADII, spacing)
    k = int(np.argmin(np.hypot(loop[:, 0] - COURSE_START[0], loop[:, 1] - COURSE_START[1])))
    return np.roll(loop, -k, axis=0)
