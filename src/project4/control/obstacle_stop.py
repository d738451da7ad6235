"""Whether the lidar sees an obstacle on the path ahead, inside the distance the car needs to stop.

The corridor is the band of half-width `half_width` [m] (half the car's width plus a margin) around the path
from the car's nearest path point to `length` metres further along it, with `length` the braking distance
v^2 / (2 a_brake) plus a margin: the car stops before an obstacle at distance d when v <= sqrt(2 d a_brake),
the admissible velocities of Fox, Burgard and Thrun's dynamic window approach (IEEE RAM 4(1), 1997). A scan point
is inside when it lies within half_width of the path samples taken every `step` metres along that stretch
(the nearest sample overestimates the distance to the path by at most step^2 / (8 half_width)). The walls
stay outside as long as the path keeps more clearance than half_width.
"""
import numpy as np

from project4.geometry import compose
from project4.laser_scan import LaserScan

SAMPLE_STEP = 0.05   # [m] between path samples of the corridor


def stopping_distance(speed, a_brake, margin):
    """[m] v^2 / (2 a_brake) + margin for speed v [m/s] (negative taken as 0) and a_brake [m/s^2] > 0."""
    v = max(float(speed), 0.0)
    return v * v / (2.0 * float(a_brake)) + float(margin)


def corridor_samples(points_at, s_from, length, step=SAMPLE_STEP):
    """(K, 2) path points [m] at most `step` metres apart from arc length s_from to s_from + length [m] (both
    ends included); points_at(s) gives the path points (K, 2) at arc lengths s (K,)."""
    n = max(int(np.ceil(length / step)), 1)
    return np.asarray(points_at(s_from + np.linspace(0.0, length, n + 1)), dtype=float).reshape(-1, 2)


def obstacle_ahead(points, centers, half_width, min_points=1):
    """The distance along the corridor [m] (from its first sample) of the nearest obstacle, or None.

    points: (N, 2) scan points [m] in the path's frame (NaN rows are ignored); centers: (K, 2) the corridor's
    path samples, evenly spaced from the car on (corridor_samples); half_width [m]; min_points: the scan
    points inside needed for an obstacle (fewer are taken as noise). The distance is the arc length of the
    sample nearest the obstacle's nearest point.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    if len(pts) == 0 or len(c) == 0:
        return None
    pts = pts[np.isfinite(pts).all(axis=1)]
    # only points near the corridor's bounding box go into the (N, K) distance table
    lo, hi = c.min(axis=0) - half_width, c.max(axis=0) + half_width
    pts = pts[((pts >= lo) & (pts <= hi)).all(axis=1)]
    if len(pts) < min_points:
        return None
    d2 = ((pts[:, None, :] - c[None, :, :]) ** 2).sum(axis=2)   # (N, K)
    nearest = d2.argmin(axis=1)
    inside = d2[np.arange(len(pts)), nearest] <= half_width * half_width
    if int(inside.sum()) < min_points:
        return None
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(c, axis=0).T))])
    return float(s[nearest[inside]].min())


def scan_points(scan: LaserScan, laser_pose, pose):
    """(N, 2) points [m] in the frame of `pose` (the base's pose (3,), e.g. in the map) of the valid readings
    (finite, within [range_min, range_max]) of a LaserScan taken by a laser at `laser_pose` (3,) in the base frame."""
    r, a = scan.ranges, scan.angles
    ok = np.isfinite(r) & (r >= scan.range_min) & (r <= scan.range_max)
    r, a = r[ok], a[ok]
    lx, ly, la = compose(np.asarray(pose, dtype=float), np.asarray(laser_pose, dtype=float))
    return np.column_stack([lx + r * np.cos(la + a), ly + r * np.sin(la + a)])
