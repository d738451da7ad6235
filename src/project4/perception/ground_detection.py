"""Ground pixels of a depth image: normals, a floor plane fitted from a prior, and the two per-pixel tests.

A pixel is ground where its surface normal (project4.perception.normals) is within max_ground_angle of
the fitted floor plane's normal and its point lies within max_ground_height of the plane
(project4.perception.floor_plane). The candidates of the plane fit are every ransac_stride-th pixel whose
normal and height already pass those tests against the prior plane, widened to the prior's gate.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .config import GroundDetectionConfig
from .floor_plane import (FloorPrior, Plane, fit_floor, height_pitch_roll, optical_to_base, plane_from_mount,
                          ransac_plane)
from .normals import normal_channels
from .pinhole import PinholeCamera


class GroundResult(NamedTuple):
    """One frame's detection. mask (H, W) bool ground; plane in the optical frame; the camera's height [m],
    pitch and roll [rad] that the plane implies; inlier_share: the share of valid pixels within
    ransac_threshold of the plane; n_valid: pixels with a valid depth; status: '' when the plane was fitted,
    else why the prior's plane stands ('few_points', 'gate')."""
    mask: np.ndarray
    plane: Plane
    height: float
    pitch: float
    roll: float
    inlier_share: float
    n_valid: int
    status: str
    points: np.ndarray      # (H, W, 3) [m] optical frame, NaN where invalid
    heights: np.ndarray     # (H, W) [m] above the plane, NaN where invalid


def configured_mount(config: GroundDetectionConfig) -> np.ndarray:
    """4x4 base_link <- optical frame of the config's camera_* mount."""
    return optical_to_base(config.camera_x, config.camera_y, config.camera_height, config.camera_pitch,
                           config.camera_roll, config.camera_yaw)


def mount_prior(config: GroundDetectionConfig, base_from_optical: np.ndarray | None = None) -> FloorPrior:
    """The floor prior from a base_link <- optical transform (tf), or from the config's camera_* mount."""
    if base_from_optical is None:
        base_from_optical = configured_mount(config)
    return FloorPrior(plane_from_mount(base_from_optical), config.prior_max_angle, config.prior_max_offset)


UP_IN_IMAGE = np.array([0.0, -1.0, 0.0])   # the optical frame's "up" (image rows grow downwards)


def dominant_plane_prior(points: np.ndarray, config: GroundDetectionConfig, rng: np.random.Generator,
                         first_row: float = 0.5, max_tilt: float = np.radians(60.0)) -> FloorPrior | None:
    """The prior of a camera without a known mount: the floor is the dominant plane (most RANSAC consensus
    within ransac_threshold, over 4 * ransac_iterations hypotheses: no gate narrows them) among the points (H, W, 3) of the image rows below `first_row` (a share of the
    height), facing up in the image within `max_tilt` [rad]; gated as the mount's prior is. None when no
    plane is found."""
    s = config.ransac_stride
    lower = points[int(first_row * points.shape[0])::s, ::s].reshape(-1, 3)
    lower = lower[np.isfinite(lower).all(axis=1)]
    wide = FloorPrior(Plane(UP_IN_IMAGE, 0.0), max_tilt, np.inf)
    plane, consensus = ransac_plane(lower, wide, 4 * config.ransac_iterations, config.ransac_threshold, rng)
    if plane is None or consensus < config.min_plane_points:
        return None
    return FloorPrior(plane, config.prior_max_angle, config.prior_max_offset)


class GroundDetector:
    """Detects the ground in depth images of one camera. rng: RANSAC's generator."""

    def __init__(self, config: GroundDetectionConfig, camera: PinholeCamera, rng: np.random.Generator):
        self.config = config.validate()
        self.camera = camera.validate()
        self.rng = rng
        self.rays = camera.pixel_rays().astype(np.float32)

    def points(self, depth: np.ndarray) -> np.ndarray:
        """(H, W, 3) points [m] in the optical frame; NaN outside [min_depth, max_depth] or non-finite."""
        depth = np.asarray(depth, dtype=np.float32)
        if depth.shape != self.rays.shape[:2]:
            raise ValueError(f'depth image is {depth.shape[1]}x{depth.shape[0]}, the camera '
                             f'{self.camera.width}x{self.camera.height}')
        cfg = self.config
        with np.errstate(invalid='ignore'):
            bad = ~((depth >= cfg.min_depth) & (depth <= cfg.max_depth))
        depth = np.where(bad, np.float32(np.nan), depth)
        return self.rays * depth[..., None]

    def detect(self, depth: np.ndarray, prior: FloorPrior) -> GroundResult:
        """Ground of one depth image [m] (H, W) along the optical axis, NaN/0/out-of-range invalid."""
        cfg = self.config
        points = self.points(depth)
        nx, ny, nz = normal_channels(points[..., 0], points[..., 1], points[..., 2], cfg.normal_radius,
                                     cfg.min_normal_support)
        n_valid = int(np.count_nonzero(np.isfinite(points[..., 2])))

        s = cfg.ransac_stride
        pick = (slice(s // 2, None, s), slice(s // 2, None, s))
        sub_p = points[pick].reshape(-1, 3)
        sub_n = np.stack([nx[pick], ny[pick], nz[pick]], axis=-1).reshape(-1, 3)
        with np.errstate(invalid='ignore'):
            near = np.abs(prior.plane.heights(sub_p)) <= cfg.max_ground_height + prior.max_offset
            flat = sub_n @ prior.plane.normal >= np.cos(cfg.max_ground_angle + prior.max_angle)
        cand = near & flat
        fit = fit_floor(sub_p[cand], prior, self.rng, cfg.ransac_iterations, cfg.ransac_threshold,
                        cfg.irls_iterations, cfg.min_plane_points, sub_n[cand], cfg.max_ground_angle)
        plane = fit.plane
        heights = plane.heights(points)
        a, b, c = plane.normal.astype(np.float32)
        with np.errstate(invalid='ignore'):
            abs_h = np.abs(heights)
            mask = (abs_h <= cfg.max_ground_height) & (nx * a + ny * b + nz * c >= np.cos(cfg.max_ground_angle))
            inliers = int(np.count_nonzero(abs_h <= cfg.ransac_threshold))
        height, pitch, roll = height_pitch_roll(plane)
        share = inliers / n_valid if n_valid else 0.0
        return GroundResult(mask, plane, height, pitch, roll, share, n_valid, fit.status, points, heights)
