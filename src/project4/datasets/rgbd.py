"""Real RGB-D frames (../shared/data/rgbd/, its SOURCES.md): slambook2 ch. 5's five Kinect frames with camera
poses, and one TUM RGB-D benchmark frame.

A frame is its depth [m] (NaN = no reading), its colour (RGB), the camera's intrinsics and, where given,
the camera-to-world pose (4x4: a point p in the camera's optical frame is at pose @ p in the world).
"""
from __future__ import annotations

import os
from typing import NamedTuple

import cv2
import numpy as np

from project4.datasets.errors import DatasetError
from project4.perception.pinhole import PinholeCamera

SLAMBOOK_CAMERA = PinholeCamera(640, 480, 518.0, 519.0, 325.5, 253.5)   # joinMap.cpp
SLAMBOOK_DEPTH_SCALE = 1000.0                                           # raw units per metre
TUM_CAMERA = PinholeCamera(640, 480, 525.0, 525.0, 319.5, 239.5)
TUM_DEPTH_SCALE = 5000.0


class RgbdFrame(NamedTuple):
    name: str
    depth: np.ndarray            # (H, W) float32 [m], NaN = no reading
    rgb: np.ndarray              # (H, W, 3) uint8
    camera: PinholeCamera
    pose: np.ndarray | None      # (4, 4) world <- optical frame, or None


def quaternion_pose(tx, ty, tz, qx, qy, qz, qw) -> np.ndarray:
    """4x4 transform of a translation and a (not necessarily unit) quaternion."""
    q = np.array([qw, qx, qy, qz], dtype=float)
    n = np.linalg.norm(q)
    if not n > 0:
        raise DatasetError('pose quaternion is zero')
    w, x, y, z = q / n
    t = np.eye(4)
    t[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    t[:3, 3] = (tx, ty, tz)
    return t


def _read(path, flags):
    image = cv2.imread(path, flags)
    if image is None:
        raise DatasetError(f'{path}: missing or not an image')
    return image


def _depth(path, scale, camera):
    raw = _read(path, cv2.IMREAD_UNCHANGED)
    if raw.dtype != np.uint16 or raw.shape != (camera.height, camera.width):
        raise DatasetError(f'{path}: expected a {camera.width}x{camera.height} 16-bit depth image, got '
                           f'{raw.dtype} {raw.shape}')
    depth = raw.astype(np.float32) / np.float32(scale)
    depth[raw == 0] = np.nan
    return depth


def load_slambook_frames(root: str) -> list[RgbdFrame]:
    """The five slambook2_ch5 frames with their poses (pose.txt: tx ty tz qx qy qz qw per line)."""
    folder = os.path.join(root, 'slambook2_ch5')
    pose_file = os.path.join(folder, 'pose.txt')
    try:
        poses = np.loadtxt(pose_file, ndmin=2)
    except (OSError, ValueError) as e:
        raise DatasetError(f'{pose_file}: {e}') from None
    if poses.shape[1] != 7:
        raise DatasetError(f'{pose_file}: expected 7 numbers per line, got {poses.shape[1]}')
    frames = []
    for k, pose in enumerate(poses, start=1):
        depth = _depth(os.path.join(folder, 'depth', f'{k}.pgm'), SLAMBOOK_DEPTH_SCALE, SLAMBOOK_CAMERA)
        bgr = _read(os.path.join(folder, 'color', f'{k}.png'), cv2.IMREAD_COLOR)
        frames.append(RgbdFrame(f'slambook2_ch5/{k}', depth, bgr[..., ::-1].copy(), SLAMBOOK_CAMERA,
                                quaternion_pose(*pose)))
    return frames


def load_tum_frame(root: str) -> RgbdFrame:
    """The TUM office frame (no pose)."""
    folder = os.path.join(root, 'tum_office')
    depth = _depth(os.path.join(folder, 'TUM_depth.png'), TUM_DEPTH_SCALE, TUM_CAMERA)
    bgr = _read(os.path.join(folder, 'TUM_color.png'), cv2.IMREAD_COLOR)
    return RgbdFrame('tum_office', depth, bgr[..., ::-1].copy(), TUM_CAMERA, None)
