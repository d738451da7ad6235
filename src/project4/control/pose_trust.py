"""Whether a localization estimate is trustworthy enough to drive on.

A pose is trusted when its reported uncertainty is within the limits: the largest position standard
deviation over all directions (the square root of the xy covariance's largest eigenvalue) at most
`max_std_xy` and the yaw's at most `max_std_yaw`. AMCL reports the whole particle set's covariance while it is
ambiguous, so a filter torn between two places is never trusted. The main node stops the car on an untrusted
or stale pose and drives again once the pose is trusted.
"""
import numpy as np


def pose_std(cov):
    """(std_xy [m], std_yaw [rad]) of a 3x3 (x, y, yaw) or a 6x6 ROS covariance (row-major or square)."""
    c = np.asarray(cov, dtype=float)
    if c.size == 36:
        c = c.reshape(6, 6)
        xy, yaw = c[:2, :2], c[5, 5]
    elif c.size == 9:
        c = c.reshape(3, 3)
        xy, yaw = c[:2, :2], c[2, 2]
    else:
        raise ValueError(f'a pose covariance is 3x3 or 6x6, got {c.size} values')
    if not np.all(np.isfinite(xy)) or not np.isfinite(yaw):
        return np.inf, np.inf
    largest = float(np.linalg.eigvalsh(0.5 * (xy + xy.T))[-1])
    return float(np.sqrt(max(largest, 0.0))), float(np.sqrt(max(yaw, 0.0)))


def pose_trusted(cov, max_std_xy, max_std_yaw):
    """Whether the covariance is within the limits (a non-finite one never is)."""
    std_xy, std_yaw = pose_std(cov)
    return std_xy <= max_std_xy and std_yaw <= max_std_yaw
