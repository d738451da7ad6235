"""Ray casting on an occupancy grid by sphere tracing on a distance field, vectorized over rays.

Used by the beam model (amcl's map_calc_range) and as a small stand-in scan simulator for offline
evaluation. A ray stops in the first blocking cell (occupied, and unknown when `unknown_blocks`, as amcl)
or where it leaves the grid; the stop point is refined by 12 bisections (to ~step / 4096 of the cell boundary).
"""
import numpy as np
from scipy import ndimage

from project4.geometry import compose, inverse


class GridRayCaster:
    """Cast rays from (x, y) [m] at angles [rad] (world frame) up to max_range [m] against a map."""

    def __init__(self, occupancy_map, unknown_blocks=True):
        self.map = occupancy_map
        blocking = occupancy_map.occupied | (occupancy_map.unknown if unknown_blocks else False)
        self.blocking = blocking
        res = occupancy_map.resolution
        if blocking.any():
            self.distance = (ndimage.distance_transform_edt(~blocking) * res).astype(np.float32)
        else:
            self.distance = np.full(blocking.shape, np.float32(1e9))
        self._res = res
        ox, oy, yaw = occupancy_map.origin
        self._grid_pose = np.array([ox, oy, yaw])

    def _lookup(self, u, v):
        """(distance [m], stop) at continuous cell coordinates; stop = blocking or outside the grid."""
        h, w = self.blocking.shape
        i = np.floor(u).astype(np.int64)
        j = np.floor(v).astype(np.int64)
        inside = (i >= 0) & (i < w) & (j >= 0) & (j < h)
        ic = np.clip(i, 0, w - 1)
        jc = np.clip(j, 0, h - 1)
        d = np.where(inside, self.distance[jc, ic], 0.0)
        stop = ~inside | self.blocking[jc, ic]
        return d, stop

    def cast(self, x, y, angles, max_range, max_iterations=2000):
        """Ranges (M,) [m] of rays from (x, y) (scalars or (M,)) along angles (M,); max_range if no hit."""
        angles = np.asarray(angles, dtype=np.float64)
        shape = np.broadcast(np.asarray(x), np.asarray(y), angles).shape
        xs = np.broadcast_to(np.asarray(x, dtype=float), shape).ravel()
        ys = np.broadcast_to(np.asarray(y, dtype=float), shape).ravel()
        th = np.broadcast_to(angles, shape).ravel()
        local = compose(inverse(self._grid_pose), np.stack([xs, ys, th], axis=-1))
        k = 1.0 / self._res
        u0, v0 = local[:, 0] * k, local[:, 1] * k
        du, dv = np.cos(local[:, 2]) * k, np.sin(local[:, 2]) * k
        m = u0.size
        result = np.full(m, float(max_range))
        t = np.zeros(m)
        t_prev = np.zeros(m)
        active = np.arange(m)
        min_step = 0.5 * self._res
        margin = 1.5 * self._res
        hit_lo, hit_hi, hit_idx = [], [], []
        for _ in range(max_iterations):
            if active.size == 0:
                break
            ta = t[active]
            d, stop = self._lookup(u0[active] + du[active] * ta, v0[active] + dv[active] * ta)
            if stop.any():
                idx = active[stop]
                hit_idx.append(idx)
                hit_lo.append(t_prev[idx])
                hit_hi.append(t[idx])
            go = active[~stop]
            step = np.maximum(d[~stop] - margin, min_step)
            t_prev[go] = t[go]
            t[go] = t[go] + step
            beyond = t[go] >= max_range
            active = go[~beyond]
        if hit_idx:
            idx = np.concatenate(hit_idx)
            lo = np.concatenate(hit_lo)
            hi = np.concatenate(hit_hi)
            for _ in range(12):
                mid = 0.5 * (lo + hi)
                _, stop = self._lookup(u0[idx] + du[idx] * mid, v0[idx] + dv[idx] * mid)
                hi = np.where(stop, mid, hi)
                lo = np.where(stop, lo, mid)
            result[idx] = np.minimum(hi, max_range)
        return result.reshape(shape)
