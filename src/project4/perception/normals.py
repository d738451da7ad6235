"""Surface normals of an organized point cloud (a depth image back-projected), vectorized and NaN-aware.

The "average 3-D gradient" method of integral-image normal estimation (Holzer, Rusu, Dixon, Gedikli, Navab,
"Adaptive neighborhood selection for real-time surface normal estimation from organized point cloud data
using integral images", IROS 2012; used for floor segmentation by Holz, Holzer, Rusu, Behnke, "Real-time
plane segmentation using RGB-D cameras", RoboCup 2011): the points are averaged over a (2r+1)^2 box (box
sums = integral images; here OpenCV's box filter, which computes the same running sums), the horizontal
tangent is the difference of the box means r pixels right and left of a pixel, the vertical one r pixels
below and above, and the normal is their cross product. Box means of points on one plane lie on it, so on
a plane the normal is exact; invalid (NaN) pixels are left out of the means.
"""
from __future__ import annotations

import cv2
import numpy as np


def box_means(channels, valid: np.ndarray, radius: int, min_support: float = 0.5):
    """[(H, W) float32] means of each channel over the valid pixels of each pixel's (2 radius + 1)^2 box
    (clipped at the image border); NaN where fewer than `min_support` of the box's pixels inside the image
    are valid."""
    h, w = valid.shape
    size = (2 * radius + 1, 2 * radius + 1)
    count = cv2.boxFilter(valid.astype(np.float32), -1, size, normalize=False, borderType=cv2.BORDER_CONSTANT)
    rows = np.minimum(np.arange(h), radius) + np.minimum(np.arange(h)[::-1], radius) + 1
    cols = np.minimum(np.arange(w), radius) + np.minimum(np.arange(w)[::-1], radius) + 1
    count[count < min_support * np.outer(rows, cols) - 1e-3] = np.nan
    out = []
    for c in channels:
        c = np.where(valid, c, np.float32(0.0)).astype(np.float32, copy=False)
        out.append(cv2.boxFilter(c, -1, size, normalize=False, borderType=cv2.BORDER_CONSTANT) / count)
    return out


def normal_channels(x: np.ndarray, y: np.ndarray, z: np.ndarray, radius: int = 2, min_support: float = 0.5):
    """(nx, ny, nz), each (H, W) float32: unit surface normals of the organized points (x, y, z) [m] (each
    (H, W), NaN where invalid; any frame with the viewpoint at its origin), turned towards the viewpoint
    (n . p < 0). NaN where the pixel is invalid or a box lacks support. At the image border the
    differences are one-sided (the border box stands for the boxes beyond it)."""
    h, w = z.shape
    r = int(radius)
    valid = np.isfinite(z)
    means = box_means((x, y, z), valid, r, min_support)
    pads = [cv2.copyMakeBorder(m, r, r, r, r, cv2.BORDER_REPLICATE) for m in means]
    tu = [p[r:r + h, 2 * r:] - p[r:r + h, :w] for p in pads]          # right box minus left box
    tv = [p[2 * r:, r:r + w] - p[:h, r:r + w] for p in pads]          # lower box minus upper box
    nx = tu[1] * tv[2] - tu[2] * tv[1]
    ny = tu[2] * tv[0] - tu[0] * tv[2]
    nz = tu[0] * tv[1] - tu[1] * tv[0]
    with np.errstate(invalid='ignore', divide='ignore'):
        scale = 1.0 / np.sqrt(nx * nx + ny * ny + nz * nz)
        scale = np.where(nx * x + ny * y + nz * z > 0.0, -scale, scale)
        scale[~valid] = np.nan
        return nx * scale, ny * scale, nz * scale


def surface_normals(points: np.ndarray, radius: int = 2, min_support: float = 0.5) -> np.ndarray:
    """(H, W, 3) unit surface normals of `points` (H, W, 3) [m]: normal_channels stacked."""
    points = np.asarray(points, dtype=np.float32)
    return np.stack(normal_channels(points[..., 0], points[..., 1], points[..., 2], radius, min_support),
                    axis=-1)
