"""Kinect v1 raw data as the UPenn ESE650 SLAM project gave it: disparity -> depth, and the RGB registration.

The formulas and the IR intrinsics are the course's (../shared/data/rgbd/SOURCES.md):
depth [m] = 1.03 / (-0.00304 d + 3.31) for an 11-bit raw disparity d (2047: no reading), and the RGB pixel
of IR pixel (i, j): i_rgb = (526.37 i - 7877.07 dd + 19276) / 585.051, j_rgb = (526.37 j + 16662) / 585.051
with dd = -0.00304 d + 3.31. i is taken as the column: the disparity-dependent term is the shift along the
IR-RGB baseline, which is horizontal on a Kinect.
"""
from __future__ import annotations

import numpy as np

from .pinhole import PinholeCamera

NO_READING = 2047            # raw value of a pixel without a disparity
ESE650_IR_CAMERA = PinholeCamera(640, 480, 585.05108211, 585.05108211, 315.83800193, 242.94140713)


def _dd(disparity):
    return -0.00304 * np.asarray(disparity, dtype=float) + 3.31


def disparity_to_depth(disparity: np.ndarray) -> np.ndarray:
    """Depth [m] of raw Kinect disparities (any shape); NaN for NO_READING and where the formula has no
    positive depth (dd <= 0)."""
    disparity = np.asarray(disparity)
    dd = _dd(disparity)
    with np.errstate(divide='ignore', invalid='ignore'):
        depth = 1.03 / dd
    depth[(dd <= 0.0) | (disparity >= NO_READING) | ~np.isfinite(depth)] = np.nan
    return depth


def rgb_pixel_of_ir(i: np.ndarray, j: np.ndarray, disparity: np.ndarray):
    """(i_rgb, j_rgb): the RGB image's column and row [px] that IR pixel (column i, row j) with raw
    disparity d sees (arrays broadcast)."""
    dd = _dd(disparity)
    i_rgb = (526.37 * np.asarray(i, dtype=float) - 7877.07 * dd + 19276.0) / 585.051
    j_rgb = (526.37 * np.asarray(j, dtype=float) + 16662.0) / 585.051
    return i_rgb, j_rgb + 0.0 * dd


def register_color(rgb: np.ndarray, disparity: np.ndarray) -> np.ndarray:
    """(H, W, 3) colour of every IR pixel of `disparity` (H, W), sampled (nearest) from `rgb` (Hc, Wc, 3);
    0 where the RGB pixel falls outside the image or there is no reading."""
    h, w = disparity.shape
    jj, ii = np.mgrid[0:h, 0:w]
    i_rgb, j_rgb = rgb_pixel_of_ir(ii, jj, disparity)
    col, row = np.rint(i_rgb).astype(np.int64), np.rint(j_rgb).astype(np.int64)
    ok = (col >= 0) & (col < rgb.shape[1]) & (row >= 0) & (row < rgb.shape[0]) & (disparity < NO_READING)
    out = np.zeros((h, w, 3), dtype=rgb.dtype)
    out[ok] = rgb[row[ok], col[ok]]
    return out
