"""Planar rigid-body geometry (SE(2)) on poses (x [m], y [m], theta [rad]), vectorized over leading axes."""
import math

import numpy as np


def wrap_angle(a):
    """Angle(s) [rad] wrapped to [-pi, pi)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def yaw_from_quaternion(x, y, z, w):
    """Yaw [rad] (rotation about z, in [-pi, pi]) of the unit quaternion (x, y, z, w); scalars or arrays."""
    x, y, z, w = (np.asarray(v, dtype=float) for v in (x, y, z, w))
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def compose(a, b):
    """a (+) b: pose b, given in the frame of pose a, expressed in a's parent frame. Shapes (..., 3)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.shape == (3,) and b.shape == (3,):      # one pose: the same formulas on Python floats (faster)
        ax, ay, at = a.tolist()
        bx, by, bt = b.tolist()
        c, s = math.cos(at), math.sin(at)
        return np.array([ax + c * bx - s * by, ay + s * bx + c * by, (at + bt + math.pi) % (2.0 * math.pi) - math.pi])
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([a[..., 0] + c * b[..., 0] - s * b[..., 1],
                     a[..., 1] + s * b[..., 0] + c * b[..., 1],
                     wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def inverse(a):
    """(-)a: the parent frame's pose seen from pose a. Shape (..., 3)."""
    a = np.asarray(a, dtype=float)
    if a.shape == (3,):
        ax, ay, at = a.tolist()
        c, s = math.cos(at), math.sin(at)
        return np.array([-c * ax - s * ay, s * ax - c * ay, (-at + math.pi) % (2.0 * math.pi) - math.pi])
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([-c * a[..., 0] - s * a[..., 1],
                     s * a[..., 0] - c * a[..., 1],
                     wrap_angle(-a[..., 2])], axis=-1)


def relative(a, b):
    """(-)a (+) b: pose b expressed in the frame of pose a. Shapes (..., 3)."""
    return compose(inverse(a), b)


def transform_points(pose, points):
    """Points (N, 2) given in the frame of `pose` (3,) -> the parent frame, (N, 2)."""
    pose = np.asarray(pose, dtype=float)
    points = np.asarray(points, dtype=float)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return points @ np.array([[c, s], [-s, c]]) + pose[:2]


def ray_segment_ranges(origin, angles, segments):
    """Ranges (B,) [m] from origin (x, y) along the world-frame directions angles (B,) [rad] to the nearest of the
    line segments (S, 4) = (x0, y0, x1, y1) [m]; inf where a ray meets none (exact ray casting, for synthetic scans)."""
    origin = np.asarray(origin, dtype=float)[:2]
    segments = np.asarray(segments, dtype=float).reshape(-1, 4)
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)             # (B, 2) ray directions
    p, e = segments[:, :2], segments[:, 2:] - segments[:, :2]          # (S, 2) start, direction
    den = d[:, None, 0] * e[None, :, 1] - d[:, None, 1] * e[None, :, 0]
    w = p[None, :, :] - origin[None, None, :]
    with np.errstate(divide='ignore', invalid='ignore'):
        t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den   # along the ray [m]
        u = (w[..., 0] * d[:, None, 1] - w[..., 1] * d[:, None, 0]) / den   # along the segment (0..1)
    hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    return np.where(hit, t, np.inf).min(axis=1)
