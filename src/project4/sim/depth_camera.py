"""A simulated RGB-D camera (structured-light like a Kinect v1) in the simulator's world.

The world is the map's walls (`project4.sim.walls`: occupied, unknown and outside cells) extruded from the
floor z = 0 up to `wall_height`, over a flat floor that carries a `FloorTexture`. The floor is base_link's
z = 0 plane (the planar simulator's car stands on it). The camera is a pinhole (`PinholeCamera`) at
`camera_x, camera_y, camera_z` in base_link, pitched down by `camera_pitch`; frames base_link ->
camera_link -> camera_optical as `project4.perception.pinhole` defines them.

Rendering, vectorized, nothing per pixel in Python: a pixel's ray keeps one horizontal direction
(azimuth) and rises or falls linearly with distance, so it meets the first wall along its azimuth (a ray
that clears that wall's top rises and clears every wall behind it too), or the floor before it, or
nothing. The azimuth of every pixel relative to the car, the floor distance and the floor point in base_link
depend only on the mount and are computed once. Per frame, one 2-D fan of `FAN_OVERSAMPLING` rays per
image column, evenly spaced over the image's azimuth span, is cast with the lidar's `RayCaster`. A pixel's
horizontal wall distance s follows from the two fan rays around its azimuth a (angles p0 <= a <= p1,
ranges r0, r1) by intersecting its ray with the chord through their hit points,

    1 / s = (sin(p1 - a) / r0 + sin(a - p0) / r1) / sin(p1 - p0),

exact whenever both hit the same straight wall; where the two ranges jump (an edge) or one ray sees
nothing, the nearer fan ray's range is taken. Then depth along the optical axis is the closed form of the
floor (z = 0) or the wall (at s) intersection, whichever comes first; beyond `max_depth`, below
`min_depth`, or over the wall tops there is nothing (NaN).

Noise: depth gets Gaussian noise of std `depth_noise_coefficient * z**2` (the quadratic growth of a
structured-light sensor's random error with depth: Khoshelham & Elberink, "Accuracy and Resolution of
Kinect Depth Data for Indoor Mapping Applications", Sensors 12(2), 2012: 1.5 mm at 1 m to about 4 cm at
5 m), and each pixel drops out (NaN) with `dropout_probability`. The colour image is noise-free: the floor
texture (nearest cell) where the pixel sees floor, `wall_color` dimmed with distance on walls,
`sky_color` where a ray passes over every wall. Colour is rendered for every surface in view, also
beyond the depth range; labels (0 none, 1 floor, 2 wall) mark the surface of every pixel with a depth in
range before noise and dropouts.
"""
import math
import os
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np
import yaml

from project4.maps.errors import MapError
from project4.maps.floor_texture import draw_floor_texture, load_floor_texture
from project4.perception.pinhole import LINK_FROM_OPTICAL, PinholeCamera, camera_link_to_base

LABEL_NONE, LABEL_FLOOR, LABEL_WALL = 0, 1, 2
FAN_OVERSAMPLING = 2  # 2-D rays cast per image column
# A fan ray pair whose ranges differ by more than this share of the nearer is an edge, not one wall.
# One straight wall's ranges differ by r tan(incidence) * ray spacing: this admits incidences up to ~87 deg.
EDGE_JUMP = 0.05
WALL_SHADE_DISTANCE = 8.0  # [m] a wall this far shows half its colour


@dataclass(frozen=True)
class DepthCameraConfig:
    """The simulated depth camera's parameters (the simulator node reads them from ~camera/<name>).

    Defaults: the racecar's front RGB-D camera (the RealSense D435i of the MIT RACECAR: 87 deg horizontal
    field of view; 58 deg, a Kinect v1's, sees too little of a corridor's inside after each turn for the
    ground map's coverage target) at 320x240, 0.1 m ahead of the lidar (laser_x 0.265),
    0.12 m above the floor, pitched down 15 deg; its depth noise as a structured-light sensor's.
    """

    width: int = 320                     # [px] image width
    height: int = 240                    # [px] image height
    horizontal_fov: float = 1.5184       # [rad] (87 deg; square pixels, principal point at the centre)
    rate: float = 15.0                   # [Hz] frames
    camera_x: float = 0.365              # [m] camera_link in base_link
    camera_y: float = 0.0                # [m] camera_link's lateral offset in base_link
    camera_z: float = 0.12               # [m] above the floor
    camera_pitch: float = 0.2618         # [rad] down (15 deg)
    min_depth: float = 0.1               # [m] along the optical axis; nearer reads NaN
    max_depth: float = 5.0               # [m]; farther reads NaN
    depth_noise_coefficient: float = 0.0016  # [1/m] depth noise std = this * depth^2
    dropout_probability: float = 0.005   # chance a pixel reads NaN
    wall_height: float = 0.5             # [m] walls rise from the floor to this height
    floor_texture: str = ''              # floor texture YAML (project4.maps.floor_texture); '' = the map
    #                                      YAML's `floor_texture` field, else tiles drawn for the map's grid
    wall_color: tuple = (170, 80, 60)    # RGB of the walls
    sky_color: tuple = (200, 210, 225)   # RGB above the walls

    def validate(self):
        """Raise ValueError naming the first parameter with an impossible value."""
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f'camera parameter {f.name} must be finite, got {value!r}')
        for name in ('width', 'height', 'rate', 'camera_z', 'max_depth', 'wall_height'):
            if not getattr(self, name) > 0:
                raise ValueError(f'camera parameter {name} must be positive, got {getattr(self, name)!r}')
        for name in ('min_depth', 'depth_noise_coefficient'):
            if not getattr(self, name) >= 0:
                raise ValueError(f'camera parameter {name} must be >= 0, got {getattr(self, name)!r}')
        if not 0 < self.horizontal_fov < 3.0:
            raise ValueError(f'camera parameter horizontal_fov must lie in (0, 3) rad, got {self.horizontal_fov!r}')
        if not abs(self.camera_pitch) < 1.2:
            raise ValueError(f'camera parameter camera_pitch must lie within +-1.2 rad, got {self.camera_pitch!r}')
        if not self.min_depth < self.max_depth:
            raise ValueError(f'camera parameter max_depth ({self.max_depth!r}) must exceed min_depth '
                             f'({self.min_depth!r})')
        if not 0 <= self.dropout_probability <= 1:
            raise ValueError(f'camera parameter dropout_probability must lie in [0, 1], '
                             f'got {self.dropout_probability!r}')
        if not self.camera_z < self.wall_height:
            raise ValueError(f'camera parameter camera_z ({self.camera_z!r}) must lie below wall_height '
                             f'({self.wall_height!r})')
        for name in ('wall_color', 'sky_color'):
            value = getattr(self, name)
            try:
                ok = len(value) == 3 and all(0 <= float(v) <= 255 for v in value)
            except (TypeError, ValueError):
                ok = False
            if not ok:
                raise ValueError(f'camera parameter {name} must be three values in 0..255, got {value!r}')
        return self

    def intrinsics(self) -> PinholeCamera:
        return PinholeCamera.from_fov(self.width, self.height, self.horizontal_fov)

    def link_to_base(self) -> np.ndarray:
        """4x4 base_link <- camera_link."""
        return camera_link_to_base(self.camera_x, self.camera_y, self.camera_z, self.camera_pitch)

    def optical_to_base(self) -> np.ndarray:
        """4x4 base_link <- camera_optical."""
        t = self.link_to_base()
        t[:3, :3] = t[:3, :3] @ LINK_FROM_OPTICAL
        return t


class CameraFrame(NamedTuple):
    """One rendered frame: depth (H, W) float32 [m] along the optical axis (NaN = nothing), rgb (H, W, 3)
    uint8, labels (H, W) uint8 (LABEL_NONE, LABEL_FLOOR, LABEL_WALL); base_pose (3,) the car's world pose."""
    depth: np.ndarray
    rgb: np.ndarray
    labels: np.ndarray
    base_pose: np.ndarray


class DepthCamera:
    """Renders CameraFrames for base_link poses in one world (a `RayCaster` and a `FloorTexture`)."""

    def __init__(self, config: DepthCameraConfig, caster, texture):
        self.config = c = config.validate()
        self.caster = caster
        self.texture = texture
        self.camera = c.intrinsics()
        t = c.optical_to_base()
        rays = self.camera.pixel_rays().reshape(-1, 3) @ t[:3, :3].T  # base_link direction per unit depth
        rx, ry, rz = rays[:, 0], rays[:, 1], rays[:, 2]
        h = np.hypot(rx, ry)  # horizontal distance per unit depth
        azimuth = np.arctan2(ry, rx)  # relative to the car's heading
        n = FAN_OVERSAMPLING * c.width
        lo, hi = float(azimuth.min()), float(azimuth.max())
        pad = 1e-6 * (hi - lo)
        self.fan_first, self.fan_step, self.fan_size = lo - pad, (hi - lo + 2 * pad) / (n - 1), n
        f = (azimuth - self.fan_first) / self.fan_step
        k = np.clip(np.floor(f).astype(np.intp), 0, n - 2)
        p0 = self.fan_first + k * self.fan_step
        sin_step = math.sin(self.fan_step)
        self._k = k
        self._nearest = np.clip(np.rint(f).astype(np.intp), 0, n - 1)
        self._w0 = (np.sin(p0 + self.fan_step - azimuth) / sin_step).astype(np.float32)
        self._w1 = (np.sin(azimuth - p0) / sin_step).astype(np.float32)
        self._inv_h = (1.0 / h).astype(np.float32)  # depth per horizontal metre
        # depth at which the ray reaches the wall tops (positive only for rising rays)
        with np.errstate(divide='ignore'):
            top = np.where(rz > 0, (c.wall_height - c.camera_z) / rz, np.inf)
            floor_depth = np.where(rz < 0, -c.camera_z / rz, np.inf)
        self._top_depth = top.astype(np.float32)
        self._floor_depth = floor_depth.astype(np.float32)
        cam_x, cam_y = t[0, 3], t[1, 3]
        fin = np.isfinite(floor_depth)
        # floor point in base_link (the horizon's rays never meet the floor: placed at the camera)
        self._floor_bx = np.where(fin, cam_x + np.where(fin, floor_depth, 0.0) * rx, cam_x).astype(np.float32)
        self._floor_by = np.where(fin, cam_y + np.where(fin, floor_depth, 0.0) * ry, cam_y).astype(np.float32)
        self._cam_xy = (cam_x, cam_y)
        self.cast_range = 2.0 * c.max_depth * float(h.max()) + 1.0  # [m] 2-D cast reach (colour beyond depth)
        self._wall_rgb = np.asarray(c.wall_color, np.float32)
        self._sky_rgb = np.asarray(c.sky_color, np.uint8)

    def camera_origin(self, base_pose):
        """(x, y) [m] world position of the camera for base_link world pose (x, y, yaw)."""
        x, y, yaw = (float(v) for v in base_pose)
        co, si = math.cos(yaw), math.sin(yaw)
        cx, cy = self._cam_xy
        return x + co * cx - si * cy, y + si * cx + co * cy

    def wall_distance(self, base_pose):
        """(H*W,) float32 horizontal distance [m] from the camera to the first wall along each pixel's
        azimuth (inf = none within cast_range); see the module doc."""
        yaw = float(base_pose[2])
        ranges = self.caster.cast_fan(self.camera_origin(base_pose), yaw + self.fan_first, self.fan_step,
                                      self.fan_size, self.cast_range)
        inv = np.zeros(len(ranges), np.float32)
        hit = np.isfinite(ranges) & (ranges > 0)
        inv[hit] = 1.0 / ranges[hit]
        r0, r1 = ranges[:-1], ranges[1:]
        with np.errstate(invalid='ignore'):
            pair_ok = hit[:-1] & hit[1:] & (np.abs(r1 - r0) <= EDGE_JUMP * np.minimum(r0, r1))
        k = self._k
        inv_s = np.where(pair_ok[k], self._w0 * inv[k] + self._w1 * inv[k + 1], inv[self._nearest])
        if np.any(ranges == 0):  # the camera inside a wall: everything at distance 0
            inv_s[ranges[self._nearest] == 0] = np.inf
        with np.errstate(divide='ignore'):
            return 1.0 / inv_s

    def render(self, base_pose, rng: np.random.Generator, noise=True):
        """A CameraFrame for the car at base_link world pose (x, y, yaw) [m, m, rad]; rng: the noise's
        source (unused with noise=False: the exact depth)."""
        c = self.config
        hgt, wid = c.height, c.width
        x, y, yaw = (float(v) for v in base_pose)
        s_wall = self.wall_distance(base_pose)
        with np.errstate(invalid='ignore'):
            wall_depth = s_wall * self._inv_h
        floor = self._floor_depth < wall_depth
        wall = ~floor & (wall_depth <= self._top_depth) & np.isfinite(wall_depth)
        depth = np.where(floor, self._floor_depth, np.where(wall, wall_depth, np.float32(np.nan)))
        in_range = (depth >= c.min_depth) & (depth <= c.max_depth)
        labels = np.zeros(depth.shape, np.uint8)
        labels[floor & in_range] = LABEL_FLOOR
        labels[wall & in_range] = LABEL_WALL
        depth = np.where(in_range, depth, np.float32(np.nan)).astype(np.float32)
        # colour
        rgb = np.empty((depth.size, 3), np.uint8)
        rgb[:] = self._sky_rgb
        fb = np.flatnonzero(floor)
        # texture cell of each floor point: cell = A (bx, by) + b, the base_link -> texture grid affine map
        tex = self.texture
        tx, ty, tyaw = tex.origin
        to_grid = np.array([[math.cos(tyaw), math.sin(tyaw)], [-math.sin(tyaw), math.cos(tyaw)]]) / tex.resolution
        a = (to_grid @ np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])).astype(np.float32)
        b = to_grid @ (x - tx, y - ty)
        bx, by = self._floor_bx[fb], self._floor_by[fb]
        ti = np.floor(a[0, 0] * bx + a[0, 1] * by + np.float32(b[0])).astype(np.intp)
        tj = np.floor(a[1, 0] * bx + a[1, 1] * by + np.float32(b[1])).astype(np.intp)
        rgb[fb] = tex.colour_of_cells(ti, tj)
        wb = np.flatnonzero(wall)
        shade = 1.0 / (1.0 + s_wall[wb] / WALL_SHADE_DISTANCE)
        rgb[wb] = (shade[:, None] * self._wall_rgb).astype(np.uint8)
        if noise:
            if c.depth_noise_coefficient > 0:
                depth += (c.depth_noise_coefficient * depth * depth) * rng.standard_normal(depth.size, np.float32)
            if c.dropout_probability > 0:
                depth[rng.random(depth.size, np.float32) < c.dropout_probability] = np.nan
        return CameraFrame(depth.reshape(hgt, wid), rgb.reshape(hgt, wid, 3), labels.reshape(hgt, wid),
                           np.array([x, y, yaw]))


def default_floor_texture(occupancy_map):
    """Tiles without lane lines on `occupancy_map`'s grid (`draw_floor_texture`'s defaults): the floor of a
    map that names no texture."""
    return draw_floor_texture(occupancy_map)


def resolve_floor_texture(texture_yaml, map_yaml, occupancy_map):
    """The floor texture of a world: `texture_yaml` when given, else the file the map YAML's
    `floor_texture` field names (relative to the map YAML), else `default_floor_texture(occupancy_map)`.

    Raises MapError when a named texture cannot be read."""
    if not texture_yaml and map_yaml:
        try:
            with open(map_yaml, 'r', encoding='utf-8') as f:
                doc = yaml.safe_load(f)
        except (OSError, yaml.YAMLError) as e:
            raise MapError(f'{map_yaml}: cannot read map YAML: {str(e).splitlines()[0]}') from None
        name = doc.get('floor_texture') if isinstance(doc, dict) else None
        if name:
            texture_yaml = name if os.path.isabs(name) else os.path.join(os.path.dirname(os.path.abspath(map_yaml)),
                                                                         name)
    if texture_yaml:
        return load_floor_texture(texture_yaml)
    return default_floor_texture(occupancy_map)
