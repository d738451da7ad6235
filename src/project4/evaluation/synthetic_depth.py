"""Synthetic depth frames with ground-truth labels: a floor (base_link z = 0) and axis-aligned boxes.

Rays are cut with the floor and with each box by the slab method (Kay & Kajiya 1986), vectorized over the
pixels. Range noise as a structured-light sensor has it: depth sigma = noise_coefficient * z^2
(Khoshelham & Elberink, "Accuracy and resolution of Kinect depth data", Sensors 2012: 1.425e-3 m^-1 * z^2),
and dropouts. For tests and benchmarks of the ground detector.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from project4.perception.pinhole import PinholeCamera

LABEL_NONE, LABEL_FLOOR, LABEL_OBSTACLE = 0, 1, 2


class SyntheticFrame(NamedTuple):
    """depth (H, W) float32 [m] along the optical axis (NaN: no reading); labels (H, W) uint8
    (LABEL_NONE / LABEL_FLOOR / LABEL_OBSTACLE) of the noiseless scene."""
    depth: np.ndarray
    labels: np.ndarray


def render_boxes(camera: PinholeCamera, base_from_optical: np.ndarray, boxes, max_range: float = 8.0,
                 noise_coefficient: float = 1.425e-3, dropout: float = 0.01,
                 rng: np.random.Generator | None = None) -> SyntheticFrame:
    """A frame of the floor and `boxes` ((K, 6) xmin, xmax, ymin, ymax, zmin, zmax [m] in base_link) seen by
    a camera at 4x4 base_from_optical. Hits beyond `max_range` [m] of depth are no reading."""
    rays = camera.pixel_rays().reshape(-1, 3)                  # optical, z = 1
    r, o = base_from_optical[:3, :3], base_from_optical[:3, 3]
    d = rays @ r.T                                             # base-frame direction per unit depth
    t_best = np.full(len(d), np.inf)
    label = np.zeros(len(d), dtype=np.uint8)
    with np.errstate(divide='ignore', invalid='ignore'):
        t_floor = -o[2] / d[:, 2]
        hit = (t_floor > 0) & np.isfinite(t_floor)
        t_best[hit] = t_floor[hit]
        label[hit] = LABEL_FLOOR
        for box in np.asarray(boxes, dtype=float).reshape(-1, 6):
            lo, hi = box[0::2], box[1::2]
            t1, t2 = (lo - o) / d, (hi - o) / d
            t_near = np.nanmax(np.minimum(t1, t2), axis=1)
            t_far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (t_near <= t_far) & (t_near > 0) & (t_near < t_best)
            t_best[hit] = t_near[hit]
            label[hit] = LABEL_OBSTACLE
    depth = t_best                                             # rays have z = 1: t is the depth
    label[~(depth <= max_range)] = LABEL_NONE
    depth = np.where(label == LABEL_NONE, np.nan, depth)
    if rng is not None:
        depth = depth + rng.standard_normal(len(depth)) * noise_coefficient * depth ** 2
        depth[rng.random(len(depth)) < dropout] = np.nan
    shape = (camera.height, camera.width)
    return SyntheticFrame(depth.reshape(shape).astype(np.float32), label.reshape(shape))


def default_boxes() -> np.ndarray:
    """A few obstacles in front of a car at base_link's origin: a low kerb-like box under the lidar's
    plane, a wall-like slab, a pillar (K, 6) [m]."""
    return np.array([[1.2, 1.5, -0.6, -0.1, 0.0, 0.06],
                     [2.5, 2.7, -1.5, 1.5, 0.0, 0.5],
                     [1.5, 1.7, 0.4, 0.6, 0.0, 0.5]])
