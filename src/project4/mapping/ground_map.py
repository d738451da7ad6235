"""The ground map: the floor's colour laid into the occupancy map's grid from RGB-D frames.

Each frame's ground pixels (a mask from the ground detection, with the registered colour and depth images
and the camera's intrinsics) are back-projected along the pinhole model's pixel rays (`PinholeCamera.pixel_rays`),
taken into the map frame with the map <- camera_optical transform at the frame's stamp (from tf: so it
works under AMCL and under SLAM), and dropped onto the floor plane: the cell under each point's (x, y). A
cell keeps the weighted running mean of the colours that fell into it,

    colour = sum_k w_k c_k / sum_k w_k,   w_k = d_k ** -distance_weight_power,

with d_k [m] the viewing distance (the point's Euclidean distance from the camera): near views see the floor
finely and with the least depth noise and pose leverage, so they dominate (power 2: the weight falls as the
area one pixel covers on the floor grows, as in the inverse-square weighting of depth fusion, Curless &
Levoy, "A volumetric method for building complex models from range images", SIGGRAPH 1996). The
coverage grid is free where ground was seen and unknown elsewhere (nav_msgs/OccupancyGrid values).

Saved as a `FloorTexture` (project4.maps.floor_texture: PNG with alpha = seen, YAML like a map's), atomically.
"""
import math
from dataclasses import dataclass, fields

import numpy as np

from project4.maps.floor_texture import FloorTexture, save_floor_texture
from project4.maps.occupancy import FREE, UNKNOWN, OccupancyMap


@dataclass(frozen=True)
class GroundMapConfig:
    """The ground mapper's parameters (node: ~<name>)."""

    mask_topic: str = 'ground_detection/mask'  # mono8 ground mask (255 = ground), stamped as the depth image
    map_frame: str = 'map'               # the grid's frame (the /map's)
    min_depth: float = 0.1               # [m] pixels nearer (along the optical axis) are not laid
    max_depth: float = 4.0               # [m] pixels farther are not laid (coarse and noisy floor samples)
    distance_weight_power: float = 2.0   # a sample's weight is (viewing distance [m]) ** -power
    pixel_stride: int = 1                # lay every n-th pixel of every n-th row (1 = all)
    publish_period: float = 1.0          # [s] between /ground_map and ground_map/image messages
    transform_timeout: float = 0.2       # [s] wait for tf map -> camera at the image stamp
    save_on_shutdown: str = ''           # basename written when the node stops (.png + .yaml); '' = none
    ground_value: int = 255              # mask value of a ground pixel (1 for ground_truth/camera/labels)

    def validate(self):
        """Raise ValueError naming the first parameter with an impossible value."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f'ground_mapper parameter {f.name} must be finite, got {value!r}')
        for name in ('max_depth', 'publish_period', 'pixel_stride'):
            if not getattr(self, name) > 0:
                raise ValueError(f'ground_mapper parameter {name} must be positive, got {getattr(self, name)!r}')
        for name in ('min_depth', 'distance_weight_power', 'transform_timeout'):
            if not getattr(self, name) >= 0:
                raise ValueError(f'ground_mapper parameter {name} must be >= 0, got {getattr(self, name)!r}')
        if not self.min_depth < self.max_depth:
            raise ValueError(f'ground_mapper parameter max_depth ({self.max_depth!r}) must exceed min_depth '
                             f'({self.min_depth!r})')
        if not 0 <= self.ground_value <= 255:
            raise ValueError(f'ground_mapper parameter ground_value must lie in 0..255, got {self.ground_value!r}')
        if not self.mask_topic:
            raise ValueError('ground_mapper parameter mask_topic must name a topic')
        return self


class GroundMap:
    """Weighted colour sums on a grid (shape, resolution and origin of an OccupancyMap)."""

    def __init__(self, width, height, resolution, origin=(0.0, 0.0, 0.0), config: GroundMapConfig = None):
        if width < 1 or height < 1:
            raise ValueError(f'ground map size must be positive, got {width} x {height}')
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f'ground map resolution must be a positive number of metres, got {resolution!r}')
        self.width, self.height = int(width), int(height)
        self.resolution = float(resolution)
        self.origin = tuple(float(v) for v in origin)
        self.config = (config or GroundMapConfig()).validate()
        self.weight = np.zeros(self.height * self.width)  # sum of weights per cell (flat, row-major (j, i))
        self.colour_sum = np.zeros((3, self.height * self.width))  # weighted RGB sums
        self.frames = 0
        self._rays = {}

    @classmethod
    def like(cls, occupancy_map: OccupancyMap, config: GroundMapConfig = None):
        """An empty ground map on `occupancy_map`'s grid."""
        return cls(occupancy_map.width, occupancy_map.height, occupancy_map.resolution, occupancy_map.origin, config)

    def same_grid(self, occupancy_map):
        """Whether `occupancy_map` has this map's size, resolution and origin."""
        return ((occupancy_map.width, occupancy_map.height) == (self.width, self.height)
                and occupancy_map.resolution == self.resolution
                and np.allclose(occupancy_map.origin, self.origin, rtol=0, atol=1e-9))

    def regrid(self, occupancy_map):
        """This map's colours moved onto `occupancy_map`'s grid (a map that grew or moved by whole cells keeps
        what was laid; another resolution or yaw starts empty). Returns the new GroundMap."""
        out = GroundMap.like(occupancy_map, self.config)
        out.frames = self.frames
        if occupancy_map.resolution != self.resolution or abs(occupancy_map.origin[2] - self.origin[2]) > 1e-9:
            return out
        yaw = float(self.origin[2])       # both grids turned by yaw: the offset in cells is along their axes
        offset = np.asarray(self.origin[:2], dtype=float) - np.asarray(occupancy_map.origin[:2], dtype=float)
        c, s = np.cos(yaw), np.sin(yaw)
        shift = np.array([c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1]]) / self.resolution
        di, dj = (int(round(v)) for v in shift)
        if not np.allclose(shift, (di, dj), atol=1e-6):
            return out
        src_w = self.weight.reshape(self.height, self.width)
        src_c = self.colour_sum.reshape(3, self.height, self.width)
        dst_w = out.weight.reshape(out.height, out.width)
        dst_c = out.colour_sum.reshape(3, out.height, out.width)
        j0, j1 = max(0, -dj), min(self.height, out.height - dj)
        i0, i1 = max(0, -di), min(self.width, out.width - di)
        if j0 < j1 and i0 < i1:
            dst_w[j0 + dj:j1 + dj, i0 + di:i1 + di] = src_w[j0:j1, i0:i1]
            dst_c[:, j0 + dj:j1 + dj, i0 + di:i1 + di] = src_c[:, j0:j1, i0:i1]
        return out

    def _pixel_rays(self, camera):
        """(N, 3) float32 rays (z = 1) of the pixels of every pixel_stride-th row and column, and their
        squared lengths (N,), cached per camera."""
        s = self.config.pixel_stride
        key = (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, s)
        rays = self._rays.get(key)
        if rays is None:
            r = np.ascontiguousarray(camera.pixel_rays()[::s, ::s].reshape(-1, 3), dtype=np.float32)
            rays = self._rays[key] = (r, np.einsum('ij,ij->i', r, r))
        return rays

    def add_frame(self, mask, rgb, depth, camera, map_from_optical):
        """Lay one frame's ground pixels; returns how many pixels were laid.

        mask: (H, W) bool (True = ground) or uint8 (config.ground_value = ground); rgb: (H, W, 3) uint8
        registered to the depth; depth: (H, W) [m] along the optical axis (NaN = none); camera: the
        PinholeCamera of these images; map_from_optical: 4x4 map <- camera optical frame at the frame's
        stamp. ValueError on mismatched shapes or a non-finite transform.
        """
        c = self.config
        shape = (camera.height, camera.width)
        depth = np.asarray(depth)
        mask = np.asarray(mask)
        rgb = np.asarray(rgb)
        if depth.shape != shape or mask.shape != shape or rgb.shape != shape + (3,):
            raise ValueError(f'ground map frame: depth {depth.shape}, mask {mask.shape} and colour {rgb.shape} '
                             f'must match the camera\'s {shape[1]}x{shape[0]} (colour with 3 channels)')
        t = np.asarray(map_from_optical, dtype=np.float64)
        if t.shape != (4, 4) or not np.all(np.isfinite(t)):
            raise ValueError('ground map frame: map <- camera transform must be a finite 4x4 matrix')
        s = c.pixel_stride
        if s > 1:
            depth, mask, rgb = depth[::s, ::s], mask[::s, ::s], rgb[::s, ::s]
        z = depth.astype(np.float32, copy=False).ravel()
        ground = (mask if mask.dtype == bool else mask == c.ground_value).ravel()
        with np.errstate(invalid='ignore'):
            use = np.flatnonzero(ground & (z >= c.min_depth) & (z <= c.max_depth))
        self.frames += 1
        if use.size == 0:
            return 0
        rays, norm2 = self._pixel_rays(camera)
        z = z[use]
        # cell coordinates of the points: cells = A (z * ray) + b, A = rows of R(-yaw) R_map_optical / resolution
        ox, oy, yaw = self.origin
        co, si = math.cos(yaw), math.sin(yaw)
        to_grid = np.array([[co, si], [-si, co]]) / self.resolution
        a = to_grid @ t[:2, :3]
        b = to_grid @ (t[:2, 3] - (ox, oy))
        uv = rays[use] @ a.T.astype(np.float32)  # (N, 2)
        i = np.floor(z * uv[:, 0] + np.float32(b[0])).astype(np.intp)
        j = np.floor(z * uv[:, 1] + np.float32(b[1])).astype(np.intp)
        inside = (i >= 0) & (i < self.width) & (j >= 0) & (j < self.height)
        if not inside.all():
            use, z, i, j = use[inside], z[inside], i[inside], j[inside]
        cell = j * self.width + i
        d2 = (z * z * norm2[use]).astype(np.float64)  # squared viewing distance [m^2]
        p = c.distance_weight_power
        w = 1.0 / d2 if p == 2.0 else d2 ** (-0.5 * p)
        n = self.width * self.height
        self.weight += np.bincount(cell, w, n)
        colours = rgb.reshape(-1, 3)[use]
        for k in range(3):
            self.colour_sum[k] += np.bincount(cell, w * colours[:, k], n)
        return int(cell.size)

    @property
    def seen(self):
        """(height, width) bool: cells where ground was laid."""
        return (self.weight > 0).reshape(self.height, self.width)

    def colour(self):
        """(height, width, 3) uint8 mean colour per cell (row 0 at the bottom; 0 where nothing was laid)."""
        out = np.zeros((3, self.height * self.width))
        seen = self.weight > 0
        out[:, seen] = self.colour_sum[:, seen] / self.weight[seen]
        return np.clip(np.rint(out), 0, 255).astype(np.uint8).T.reshape(self.height, self.width, 3)

    def coverage(self):
        """OccupancyMap on this grid: FREE where ground was seen, UNKNOWN elsewhere."""
        data = np.where(self.seen, FREE, UNKNOWN).astype(np.int8)
        return OccupancyMap(data, self.resolution, self.origin)

    def texture(self):
        """The map as a FloorTexture (valid = seen)."""
        return FloorTexture(self.colour(), self.resolution, self.origin, self.seen)

    def save(self, basename):
        """Write basename.png (RGBA, alpha 255 where seen) and basename.yaml atomically; returns the YAML path."""
        return save_floor_texture(self.texture(), basename, extra={'frames': self.frames})
