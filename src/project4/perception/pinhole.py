"""The pinhole camera model and the camera's frames (REP 103 / REP 105).

`camera_link` is a body frame (x forward, y left, z up); the optical frame `camera_optical` has z along the
optical axis, x right and y down in the image, as sensor_msgs/CameraInfo assumes. Hartley & Zisserman,
"Multiple View Geometry", ch. 6.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Columns: the optical frame's axes x (right), y (down), z (forward) written in camera_link.
LINK_FROM_OPTICAL = np.array([[0.0, 0.0, 1.0],
                              [-1.0, 0.0, 0.0],
                              [0.0, -1.0, 0.0]])


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics of an undistorted pinhole camera: image size [px], focal lengths and principal point [px]."""
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def validate(self) -> "PinholeCamera":
        if self.width < 1 or self.height < 1:
            raise ValueError(f"camera size must be positive, got {self.width}x{self.height}")
        if not (np.isfinite(self.fx) and np.isfinite(self.fy) and self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths must be positive, got fx={self.fx}, fy={self.fy}")
        return self

    @classmethod
    def from_fov(cls, width: int, height: int, horizontal_fov: float) -> "PinholeCamera":
        """Square pixels, principal point at the image centre, `horizontal_fov` [rad] across the width."""
        f = 0.5 * width / np.tan(0.5 * horizontal_fov)
        return cls(int(width), int(height), f, f, 0.5 * (width - 1), 0.5 * (height - 1)).validate()

    @classmethod
    def from_k(cls, k, width: int, height: int) -> "PinholeCamera":
        """From CameraInfo's row-major 3x3 K."""
        k = np.asarray(k, dtype=float).reshape(3, 3)
        return cls(int(width), int(height), k[0, 0], k[1, 1], k[0, 2], k[1, 2]).validate()

    def k(self) -> np.ndarray:
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def pixel_rays(self) -> np.ndarray:
        """(H, W, 3) ray of every pixel centre in the optical frame, scaled to z = 1 (so depth * ray = point)."""
        u = np.arange(self.width, dtype=float)
        v = np.arange(self.height, dtype=float)
        uu, vv = np.meshgrid(u, v)
        return np.stack([(uu - self.cx) / self.fx, (vv - self.cy) / self.fy, np.ones_like(uu)], axis=-1)

    def backproject(self, depth: np.ndarray) -> np.ndarray:
        """(H, W, 3) points [m] in the optical frame from a depth image [m] along z (NaN stays NaN)."""
        depth = np.asarray(depth, dtype=float)
        if depth.shape != (self.height, self.width):
            raise ValueError(f"depth image is {depth.shape[1]}x{depth.shape[0]}, the camera "
                             f"{self.width}x{self.height}")
        return self.pixel_rays() * depth[..., None]


def camera_link_to_base(x: float, y: float, z: float, pitch: float, yaw: float = 0.0,
                        roll: float = 0.0) -> np.ndarray:
    """4x4 transform base_link <- camera_link of a camera mounted at (x, y, z) [m], rotated by yaw, pitch,
    roll [rad] (ZYX, as tf's static_transform_publisher takes them); a positive pitch looks down."""
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    t = np.eye(4)
    t[:3, :3] = rz @ ry @ rx
    t[:3, 3] = (x, y, z)
    return t
