"""The floor's colour as an image in map coordinates: the simulator's floor texture and the ground map's format.

A floor texture is an RGB image with a map's resolution and origin: pixel (i, j) colours the cell (i, j) of
that grid (`image[j, i]`, row 0 at the bottom as in `OccupancyMap.data`; the PNG file has row 0 at the top,
as a map_server image). Its YAML carries map_server's fields (image, resolution, origin, negate,
occupied_thresh, free_thresh), so `project4.maps.map_io.read_map_yaml` checks it, plus `kind:
floor_texture`. An alpha channel, when the PNG has one, marks the cells that carry a colour (255) and those
that do not (0); the ground map is saved that way.

`draw_floor_texture` paints the default: square tiles of two tones (each tile's tone varied a little) with
painted lane lines along given polylines, on the map's grid.
"""
import os
from dataclasses import dataclass

import cv2
import numpy as np

from project4.maps.drawing import polyline_mask
from project4.maps.errors import MapError
from project4.maps.map_io import TRINARY_FREE_THRESH, TRINARY_OCCUPIED_THRESH, _atomic_write, read_map_yaml
from project4.maps.occupancy import OccupancyMap

TILE_COLOURS = ((128, 122, 112), (156, 150, 138))  # RGB of the two tile tones (a warm grey)
LANE_COLOUR = (235, 235, 225)  # RGB of painted lane lines
OUTSIDE_COLOUR = (90, 90, 90)  # RGB of the floor beyond the texture's grid


@dataclass(frozen=True, eq=False)
class FloorTexture:
    """Floor colours on a grid.

    image: (height, width, 3) uint8 RGB, `image[j, i]` the colour of cell (i, j), row 0 at the bottom.
    resolution: cell size [m]; origin: (x [m], y [m], yaw [rad]) of cell (0, 0)'s lower-left corner.
    valid: (height, width) bool, the cells that carry a colour (all of them for a drawn texture).
    """

    image: np.ndarray
    resolution: float
    origin: tuple = (0.0, 0.0, 0.0)
    valid: np.ndarray = None

    def __post_init__(self):
        image = np.ascontiguousarray(self.image, dtype=np.uint8)
        if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] == 0 or image.shape[1] == 0:
            raise ValueError(f'floor texture must be a (height, width, 3) RGB array, got shape {image.shape}')
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f'floor texture resolution must be a positive number of metres, got {self.resolution!r}')
        valid = np.ones(image.shape[:2], bool) if self.valid is None else np.asarray(self.valid, dtype=bool)
        if valid.shape != image.shape[:2]:
            raise ValueError(f'floor texture valid mask is {valid.shape}, the image {image.shape[:2]}')
        object.__setattr__(self, 'image', image)
        object.__setattr__(self, 'valid', valid)
        object.__setattr__(self, 'resolution', float(self.resolution))
        object.__setattr__(self, 'origin', tuple(float(v) for v in self.origin))

    @property
    def height(self):
        return self.image.shape[0]

    @property
    def width(self):
        return self.image.shape[1]

    def grid(self):
        """An OccupancyMap with this texture's grid (all cells unknown), for its cell <-> world transforms."""
        return OccupancyMap(np.full((self.height, self.width), -1, np.int8), self.resolution, self.origin)

    def cells(self, x, y):
        """Integer cell indices (i, j) of world points x, y [m] (arrays of one shape; may lie outside)."""
        ox, oy, yaw = self.origin
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy = np.asarray(x) - ox, np.asarray(y) - oy
        inv = 1.0 / self.resolution
        return (np.floor((c * dx + s * dy) * inv).astype(np.intp),
                np.floor((-s * dx + c * dy) * inv).astype(np.intp))

    def colour_at(self, x, y):
        """(..., 3) uint8 colours of the cells under world points x, y [m] (nearest cell; OUTSIDE_COLOUR
        beyond the grid)."""
        i, j = self.cells(x, y)
        return self.colour_of_cells(i, j)

    def colour_of_cells(self, i, j):
        """(..., 3) uint8 colours of integer cells (i, j) (OUTSIDE_COLOUR beyond the grid)."""
        inside = (i >= 0) & (i < self.width) & (j >= 0) & (j < self.height)
        out = self.image[np.clip(j, 0, self.height - 1), np.clip(i, 0, self.width - 1)]
        if not np.all(inside):
            out[~inside] = OUTSIDE_COLOUR
        return out


def draw_floor_texture(occupancy_map, lane_lines=(), tile_size=0.5, lane_width=0.1, tone_jitter=6,
                       seed=0):
    """The default floor of `occupancy_map`'s grid: tiles plus lane lines.

    tile_size [m]: side of the square tiles (aligned with the grid's origin), alternating the two
    TILE_COLOURS as a checkerboard, each tile's tone shifted by a uniform integer in +-tone_jitter (seeded
    by `seed`, so a texture is reproducible). lane_lines: polylines, each (M, 2) world points [m], painted
    LANE_COLOUR, lane_width [m] wide (cells whose centre lies within lane_width / 2 of a line); a closed
    line repeats its first point at the end.
    """
    if not tile_size > 0 or not lane_width > 0:
        raise ValueError(f'tile_size and lane_width must be positive [m], got {tile_size!r}, {lane_width!r}')
    h, w, r = occupancy_map.height, occupancy_map.width, occupancy_map.resolution
    ti = np.floor((np.arange(w) + 0.5) * r / tile_size).astype(np.int64)
    tj = np.floor((np.arange(h) + 0.5) * r / tile_size).astype(np.int64)
    tone = (ti[None, :] + tj[:, None]) % 2
    rng = np.random.default_rng(seed)
    jitter = rng.integers(-tone_jitter, tone_jitter + 1, size=(tj.max() + 1, ti.max() + 1))
    shift = jitter[tj[:, None], ti[None, :]]
    image = np.asarray(TILE_COLOURS, dtype=np.int64)[tone] + shift[..., None]
    image = np.clip(image, 0, 255).astype(np.uint8)
    for line in lane_lines:
        mask = polyline_mask(occupancy_map, np.asarray(line, dtype=float), lane_width, closed=False)
        image[mask] = LANE_COLOUR
    return FloorTexture(image, r, occupancy_map.origin)


def lane_mask(texture: FloorTexture):
    """(height, width) bool: the cells painted LANE_COLOUR."""
    return np.all(texture.image == np.asarray(LANE_COLOUR, np.uint8), axis=2) & texture.valid


def save_floor_texture(texture: FloorTexture, basename, extra=None):
    """Write `basename`.png (RGB, or RGBA when some cells carry no colour) and `basename`.yaml atomically
    (image first, so a reader never sees a YAML naming a partial image); returns the YAML path.

    extra: more YAML fields {name: number or text}.
    """
    basename = os.fspath(basename)
    png_path, yaml_path = basename + '.png', basename + '.yaml'
    bgr = np.flipud(texture.image[..., ::-1])
    if not texture.valid.all():
        alpha = np.flipud(np.where(texture.valid, 255, 0).astype(np.uint8))
        bgr = np.dstack([bgr, alpha])
    ok, data = cv2.imencode('.png', np.ascontiguousarray(bgr), [cv2.IMWRITE_PNG_COMPRESSION, 9])
    if not ok:
        raise OSError(f'{png_path}: PNG encoding failed')
    _atomic_write(png_path, lambda f: f.write(data.tobytes()))
    x, y, yaw = texture.origin
    text = (f'image: {os.path.basename(png_path)}\nresolution: {float(texture.resolution)!r}\n'
            f'origin: [{float(x)!r}, {float(y)!r}, {float(yaw)!r}]\nnegate: 0\n'
            f'occupied_thresh: {TRINARY_OCCUPIED_THRESH}\nfree_thresh: {TRINARY_FREE_THRESH}\nkind: floor_texture\n')
    for key, value in (extra or {}).items():
        text += f'{key}: {value}\n'
    _atomic_write(yaml_path, lambda f: f.write(text.encode('utf-8')))
    return yaml_path


def load_floor_texture(yaml_path):
    """A FloorTexture from its YAML + PNG; raises MapError naming the file and what is wrong."""
    meta = read_map_yaml(yaml_path)
    path = meta['image']
    if not os.path.isfile(path):
        raise MapError(f'{yaml_path}: field "image": file {path} not found')
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None or img.dtype != np.uint8:
        raise MapError(f'{yaml_path}: field "image": {path} is not a readable 8-bit PNG')
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    if img.shape[2] == 4:
        valid = img[:, :, 3] > 0
        img = img[:, :, :3]
    else:
        valid = np.ones(img.shape[:2], bool)
    return FloorTexture(np.flipud(img[..., ::-1]).copy(), meta['resolution'], meta['origin'], np.flipud(valid).copy())
