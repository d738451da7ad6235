"""Exact 2-D lidar ray casting against a map's walls, and the simulated Hokuyo built on it.

Offline use (scan matcher, AMCL evaluations)::

    from project4.maps import load_map
    from project4.sim.lidar import RayCaster, cast_rays, scan_angles
    caster = RayCaster.from_map(load_map('maps/mymap.yaml'))     # build once per map (~10 ms)
    angles = scan_angles(1081, -2.356194, 2.356194)               # beam directions in the laser frame
    ranges = caster.cast_rays((x, y), theta + angles, 10.0)       # world-frame directions [rad]
    many = caster.cast_scans(poses, angles, 10.0)                 # (P, 3) sensor poses -> (P, N)
    # or, without keeping a caster: ranges = cast_rays(occupancy_map, (x, y), theta + angles, 10.0)

`ranges` (N,) float64 [m] is the exact distance from the origin to the first wall boundary along each ray;
`inf` where nothing lies within `max_range`; 0 for every ray when the origin itself lies in a wall (or
outside the grid). Walls are occupied and unknown cells and the outside of the grid
(`project4.sim.walls`). For a laser at base pose (x, y, theta) with mounting offset (0.265, 0), the origin
is (x + 0.265 cos theta, y + 0.265 sin theta). `Lidar.scan(laser_pose, rng)` adds the sensor model.

Method: the wall boundary is a set of axis-aligned segments (merged cell edges) with normals into free
space. For one origin, segments that face away from it or lie beyond `max_range` are culled; for evenly
spaced angles (a scan fan) each remaining segment is intersected only with the beams inside its angular
span (computed from its endpoints), so the work is (beams x segments crossed per beam), all in numpy, and
each beam keeps its nearest hit (`np.minimum.at`). Arbitrary angle sets fall back to a (rays x segments)
broadcast in chunks. No Python loop per beam.
"""
import math
from dataclasses import dataclass

import numpy as np

from project4.sim.walls import WallGeometry

TWO_PI = 2.0 * np.pi
_ANGLE_EPS = 1e-9  # [rad] beams this close outside a segment's span still test it (shared endpoints)


def scan_angles(num_beams, angle_min, angle_max):
    """(num_beams,) beam angles [rad] from angle_min to angle_max inclusive (LaserScan convention)."""
    if num_beams < 1:
        raise ValueError(f'num_beams must be >= 1, got {num_beams}')
    return np.linspace(angle_min, angle_max, int(num_beams))


class RayCaster:
    """Exact ray casting against fixed wall segments (world frame).

    seg_a, seg_b: (M, 2) segment endpoints [m]; seg_normal: (M, 2) unit normals pointing into free
    space (rays hit only the side the normal points to). `is_wall`: optional callable (x, y) -> bool
    telling whether a point lies inside a wall (then all ranges are 0).
    """

    def __init__(self, seg_a, seg_b, seg_normal, is_wall=None):
        a = np.asarray(seg_a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(seg_b, dtype=np.float64).reshape(-1, 2)
        n = np.asarray(seg_normal, dtype=np.float64).reshape(-1, 2)
        if not (a.shape == b.shape == n.shape):
            raise ValueError(f'segment arrays differ in shape: {a.shape}, {b.shape}, {n.shape}')
        self.ax, self.ay = a[:, 0].copy(), a[:, 1].copy()
        self.bx, self.by = b[:, 0].copy(), b[:, 1].copy()
        self.dx, self.dy = self.bx - self.ax, self.by - self.ay
        self.nx, self.ny = n[:, 0].copy(), n[:, 1].copy()
        self.offset = self.ax * self.nx + self.ay * self.ny  # n . a: the segment's line is n . p = offset
        self.xmin, self.xmax = np.minimum(self.ax, self.bx), np.maximum(self.ax, self.bx)
        self.ymin, self.ymax = np.minimum(self.ay, self.by), np.maximum(self.ay, self.by)
        self.is_wall = is_wall

    @classmethod
    def from_walls(cls, walls: WallGeometry):
        """A caster for precomputed `WallGeometry`."""
        return cls(walls.seg_a, walls.seg_b, walls.seg_normal, is_wall=walls.is_wall)

    @classmethod
    def from_map(cls, occupancy_map, outside_is_wall=True):
        """A caster for an `OccupancyMap` (occupied + unknown cells are walls)."""
        return cls.from_walls(WallGeometry.from_map(occupancy_map, outside_is_wall))

    @property
    def num_segments(self):
        """Number of wall boundary segments."""
        return len(self.ax)

    def _candidates(self, ox, oy, max_range):
        """Indices of segments facing (ox, oy) and within max_range of it."""
        facing = self.nx * ox + self.ny * oy > self.offset + 1e-9  # strictly in front (not on its line)
        ddx = np.maximum(np.maximum(self.xmin - ox, ox - self.xmax), 0.0)
        ddy = np.maximum(np.maximum(self.ymin - oy, oy - self.ymax), 0.0)
        near = ddx * ddx + ddy * ddy <= max_range * max_range
        return np.flatnonzero(facing & near)

    def cast_rays(self, origin_xy, angles, max_range):
        """(N,) float64 distances [m] from origin_xy (2,) [m] along world-frame `angles` (N,) [rad].

        inf where no wall lies within max_range [m]; zeros if the origin is inside a wall.
        """
        ox, oy = (float(v) for v in np.asarray(origin_xy, dtype=np.float64).reshape(2))
        angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        max_range = float(max_range)
        if not (np.isfinite(ox) and np.isfinite(oy)):
            raise ValueError(f'ray origin must be finite, got ({ox}, {oy})')
        if not (max_range > 0):
            raise ValueError(f'max_range must be positive, got {max_range}')
        if not np.all(np.isfinite(angles)):
            raise ValueError('ray angles must be finite')
        n = len(angles)
        if n == 0:
            return np.zeros(0)
        fan = False
        if n >= 3:
            inc = (angles[-1] - angles[0]) / (n - 1)
            fan = (1e-12 < abs(inc) and abs(inc) * n < TWO_PI + 1e-9
                   and float(np.abs(np.diff(angles) - inc).max()) <= 1e-9)
        if fan:
            return self.cast_fan((ox, oy), angles[0], inc, n, max_range)
        if self._origin_in_wall(ox, oy):
            return np.zeros(n)
        idx = self._candidates(ox, oy, max_range)
        out = self._cast_general(ox, oy, angles, idx) if len(idx) else np.full(n, np.inf)
        out[out > max_range] = np.inf
        return out

    def cast_fan(self, origin_xy, first_angle, increment, num_beams, max_range):
        """`cast_rays` for the evenly spaced world-frame angles first_angle + k increment, k < num_beams
        (the fast path, without checking the arguments beyond their finiteness)."""
        ox, oy = float(origin_xy[0]), float(origin_xy[1])
        a0, inc, n = float(first_angle), float(increment), int(num_beams)
        if not (math.isfinite(ox) and math.isfinite(oy) and math.isfinite(a0) and math.isfinite(inc)):
            raise ValueError(f'ray origin and angles must be finite, got ({ox}, {oy}), {a0}, {inc}')
        if not max_range > 0:
            raise ValueError(f'max_range must be positive, got {max_range}')
        if self._origin_in_wall(ox, oy):
            return np.zeros(n)
        idx = self._candidates(ox, oy, max_range)
        if len(idx) == 0:
            return np.full(n, np.inf)
        if abs(inc) * (n - 1) >= TWO_PI or inc == 0:  # more than one turn: the general path
            out = self._cast_general(ox, oy, a0 + inc * np.arange(n), idx)
        elif inc < 0:
            out = self._cast_fan(ox, oy, a0 + inc * (n - 1), -inc, n, idx)[::-1].copy()
        else:
            out = self._cast_fan(ox, oy, a0, inc, n, idx)
        out[out > max_range] = np.inf
        return out

    def _origin_in_wall(self, ox, oy):
        return self.is_wall is not None and bool(self.is_wall(ox, oy))

    def cast_scans(self, poses, angles, max_range):
        """(P, N) ranges for P sensor poses (P, 3) (x, y, theta) and beam angles (N,) in the sensor frame.

        One `cast_rays` per pose (the beams of each pose are vectorized).
        """
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        angles = np.asarray(angles, dtype=np.float64).reshape(-1)
        out = np.empty((len(poses), len(angles)))
        for k, (x, y, theta) in enumerate(poses):
            out[k] = self.cast_rays((x, y), theta + angles, max_range)
        return out

    def _cast_fan(self, ox, oy, a0, inc, n, idx):
        """Beams a0 + k inc (k < n, inc > 0) against candidate segments idx, by angular spans."""
        rax, ray = self.ax[idx] - ox, self.ay[idx] - oy
        rbx, rby = self.bx[idx] - ox, self.by[idx] - oy
        ua = (np.arctan2(ray, rax) - a0) % TWO_PI
        ub = (np.arctan2(rby, rbx) - a0) % TWO_PI
        ccw = rax * rby - ray * rbx > 0  # b lies counter-clockwise of a, seen from the origin
        lo = np.where(ccw, ua, ub)
        span = np.where(ccw, ub - ua, ua - ub) % TWO_PI
        span[span >= np.pi] = -1.0  # only rounding makes a facing segment span pi or more: skip it
        hi = lo + span
        # Each segment covers beams [k0, k1] and, when its span wraps past a0 + 2 pi, also [k2, k3].
        k0 = np.maximum(np.ceil((lo - _ANGLE_EPS) / inc), 0).astype(np.int64)
        k1 = np.minimum(np.floor((hi + _ANGLE_EPS) / inc), n - 1).astype(np.int64)
        k2 = np.maximum(np.ceil((lo - TWO_PI - _ANGLE_EPS) / inc), 0).astype(np.int64)
        k3 = np.minimum(np.floor((hi - TWO_PI + _ANGLE_EPS) / inc), n - 1).astype(np.int64)
        first = np.concatenate([k0, k2])
        count = np.maximum(np.concatenate([k1 - k0, k3 - k2]) + 1, 0)
        seg = np.concatenate([idx, idx])
        keep = count > 0
        first, count, seg = first[keep], count[keep], seg[keep]
        total = int(count.sum())
        out = np.full(n, np.inf)
        if total == 0:
            return out
        ends = np.cumsum(count)
        seg_rep = np.repeat(np.arange(len(seg)), count)
        beam = np.arange(total) + np.repeat(first - (ends - count), count)
        phi = a0 + inc * np.arange(n)
        cos_b, sin_b = np.cos(phi), np.sin(phi)
        # t = ((a - o) x d) / (r x d) for ray o + t r and segment a + s d.
        dx, dy = self.dx[seg], self.dy[seg]
        num = (self.ax[seg] - ox) * dy - (self.ay[seg] - oy) * dx
        denom = cos_b[beam] * dy[seg_rep] - sin_b[beam] * dx[seg_rep]
        with np.errstate(divide='ignore', invalid='ignore'):
            t = num[seg_rep] / denom
        t[~(t >= 0)] = np.inf
        np.minimum.at(out, beam, t)
        return out

    def _cast_general(self, ox, oy, angles, idx, chunk=256):
        """Any ray directions against candidate segments idx: (rays x segments) in chunks of rays."""
        rax, ray = self.ax[idx] - ox, self.ay[idx] - oy
        dx, dy = self.dx[idx], self.dy[idx]
        out = np.full(len(angles), np.inf)
        for start in range(0, len(angles), chunk):  # chunks bound memory; each chunk is vectorized
            c = np.cos(angles[start:start + chunk])[:, None]
            s = np.sin(angles[start:start + chunk])[:, None]
            denom = c * dy - s * dx
            with np.errstate(divide='ignore', invalid='ignore'):
                t = (rax * dy - ray * dx) / denom
                u = (rax * s - ray * c) / denom  # position along the segment, 0..1
            hit = (t >= 0) & (u >= -1e-12) & (u <= 1 + 1e-12)
            out[start:start + chunk] = np.where(hit, t, np.inf).min(axis=1)
        return out


def cast_rays(walls, origin_xy, angles, max_range):
    """Distances [m] along world-frame `angles` [rad] from `origin_xy` [m] to the walls (see module doc).

    walls: a `RayCaster`, a `WallGeometry` or an `OccupancyMap` (the latter two build a caster per call;
    keep a `RayCaster` when casting many scans).
    """
    if not isinstance(walls, RayCaster):
        walls = RayCaster.from_walls(walls) if isinstance(walls, WallGeometry) else RayCaster.from_map(walls)
    return walls.cast_rays(origin_xy, angles, max_range)


@dataclass(frozen=True)
class LidarModel:
    """A planar scanning lidar's geometry and noise (defaults: the Hokuyo UST-10LX/UTM-30LX of the racecar).

    angle_min, angle_max [rad] in the laser frame; range_min, range_max [m]; range_noise_std [m] Gaussian
    noise on every return; dropout_probability: chance a beam returns nothing.
    """

    num_beams: int = 1081
    angle_min: float = -2.356194
    angle_max: float = 2.356194
    range_min: float = 0.1
    range_max: float = 10.0
    range_noise_std: float = 0.01
    dropout_probability: float = 0.0

    @property
    def angle_increment(self):
        """[rad] between consecutive beams."""
        return (self.angle_max - self.angle_min) / max(self.num_beams - 1, 1)

    @property
    def angles(self):
        """(num_beams,) beam angles [rad] in the laser frame."""
        return scan_angles(self.num_beams, self.angle_min, self.angle_max)


class Lidar:
    """A simulated scan: exact ranges from a `RayCaster`, plus noise and dropouts from a `LidarModel`.

    Reading conventions (documented for every consumer): a beam with no wall within range_max, or a
    dropout, reads +inf ("no return"); noisy returns are clipped at 0; a wall closer than range_min is
    reported as measured (below range_min, so LaserScan consumers discard it).
    """

    def __init__(self, caster: RayCaster, model: LidarModel = LidarModel()):
        self.caster = caster
        self.model = model
        self._angles = model.angles

    def ideal_scan(self, laser_pose):
        """(num_beams,) float64 exact ranges [m] for a laser at world pose (x, y, theta)."""
        x, y, theta = (float(v) for v in laser_pose)
        m = self.model
        if m.num_beams < 3:
            return self.caster.cast_rays((x, y), theta + self._angles, m.range_max)
        return self.caster.cast_fan((x, y), theta + m.angle_min, m.angle_increment, m.num_beams, m.range_max)

    def scan(self, laser_pose, rng: np.random.Generator):
        """(num_beams,) float32 noisy ranges [m] for a laser at world pose (x, y, theta)."""
        ranges = self.ideal_scan(laser_pose)
        m = self.model
        if m.range_noise_std > 0:
            ranges = ranges + rng.normal(0.0, m.range_noise_std, ranges.shape)
            np.maximum(ranges, 0.0, out=ranges)
        if m.dropout_probability > 0:
            ranges[rng.random(ranges.shape) < m.dropout_probability] = np.inf
        ranges[ranges > m.range_max] = np.inf
        return ranges.astype(np.float32)
