"""Closed polylines (M, 2) [m]: resampling by arc length and discrete curvature."""
import numpy as np


def resample_closed(points, ds):
    """Resample a closed polyline (M, 2) at spacing ~ds [m], starting at points[0]."""
    closed = np.vstack([points, points[:1]])
    seg = np.hypot(*np.diff(closed, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(np.ceil(s[-1] / ds)), 8)
    t = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.column_stack([np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])])


def closed_curvature(points):
    """Signed curvature [1/m] (M,) and heading [rad] (M,) of a closed polyline, central differences."""
    prev, nxt = np.roll(points, 1, axis=0), np.roll(points, -1, axis=0)
    d1 = (nxt - prev) / 2.0
    d2 = nxt - 2 * points + prev
    ds = np.maximum(np.hypot(d1[:, 0], d1[:, 1]), 1e-9)
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / ds ** 3
    return kappa, np.arctan2(d1[:, 1], d1[:, 0])
