"""An occupancy grid in log-odds that grows to fit, updated with whole scans at once (no loop per beam).

Every beam marks the cells it crosses as more likely free (`lo_free` < 0) and, if it ended on an
obstacle, its end cell as more likely occupied (`lo_occ` > 0); log-odds are clamped to [lo_min, lo_max]
(Thrun et al., Probabilistic Robotics, Table 9.1, with the inverse sensor model reduced to two values).
Beams are traced by sampling every beam at `step`-cell steps at once, dropping a sample that falls in the
same cell as the previous sample of its beam (a straight segment never re-enters a cell, so that leaves
each crossed cell once per beam), and adding into the grid with np.bincount.

Besides the log-odds the grid counts hits and visits per cell and sums the hit endpoints, as GMapping
does: the scan matcher measures distances to a wall cell's mean hit point, not to its centre (weighted
by 1 / max(range, 1 m)^2, as a far hit's position is less certain) (a wall surface
lies anywhere within its cell, so centres would bias poses by up to half a cell). The published map
uses gmapping's rule: unknown when never visited, a wall when hits / visits > occ_thresh, free otherwise.

Layout as project4.maps.OccupancyMap: `logodds[j, i]`, row 0 at the bottom, cell (i, j) spans
origin + [i, i + 1) x [j, j + 1) cells; the grid is axis-aligned in its frame (the SLAM map frame).
"""
import numpy as np

from project4.maps import FREE, OCCUPIED, UNKNOWN, OccupancyMap


class LogOddsGrid:
    """A growing log-odds occupancy grid.

    resolution: cell size [m]; extent (xmin, ymin, xmax, ymax) [m]: the initial area covered.
    grow_margin: [m] added beyond the needed area whenever the grid grows (so it grows rarely).
    step: [cells] spacing of the samples along a beam (<= 1; at 1 a beam may skip the corner of a cell
    it only clips, which neighbouring beams cover on a dense scan).
    """

    def __init__(self, resolution, extent=(-10.0, -10.0, 10.0, 10.0), lo_occ=0.85, lo_free=-0.4,
                 lo_min=-4.0, lo_max=4.0, grow_margin=5.0, step=0.5):
        if not resolution > 0:
            raise ValueError(f'resolution must be > 0, got {resolution!r}')
        xmin, ymin, xmax, ymax = (float(v) for v in extent)
        if not (xmin < xmax and ymin < ymax):
            raise ValueError(f'empty extent {extent!r}')
        self.resolution = float(resolution)
        self.lo_occ, self.lo_free = float(lo_occ), float(lo_free)
        self.lo_min, self.lo_max = float(lo_min), float(lo_max)
        self.grow_margin = float(grow_margin)
        if not 0 < step <= 1:
            raise ValueError(f'trace step must be in (0, 1] cells, got {step!r}')
        self.step = float(step)
        self.origin = np.array([xmin, ymin])
        w = int(np.ceil((xmax - xmin) / self.resolution))
        h = int(np.ceil((ymax - ymin) / self.resolution))
        self.logodds = np.zeros((h, w), dtype=np.float32)
        self.hits = np.zeros((h, w), dtype=np.int32)
        self.visits = np.zeros((h, w), dtype=np.int32)
        self.hit_w = np.zeros((h, w))                        # sums of the hit weights per cell
        self.hit_x = np.zeros((h, w))                        # weighted sums of the hit endpoints per cell [m]
        self.hit_y = np.zeros((h, w))

    @property
    def shape(self):
        """(height, width) in cells."""
        return self.logodds.shape

    def world_to_cell(self, xy):
        """Points (..., 2) [m] -> integer cells (..., 2) as (i, j); may lie outside the grid."""
        return np.floor((np.asarray(xy, dtype=float) - self.origin) / self.resolution).astype(np.int64)

    def cell_centres(self):
        """(x (W,), y (H,)) [m]: coordinates of the cell centres along each axis."""
        h, w = self.shape
        return (self.origin[0] + (np.arange(w) + 0.5) * self.resolution,
                self.origin[1] + (np.arange(h) + 0.5) * self.resolution)

    def ensure_contains(self, lo, hi):
        """Grow the grid so the box lo (2,) .. hi (2,) [m] lies inside. Returns the (di, dj) shift of old cells."""
        h, w = self.shape
        cell_lo = np.floor((np.asarray(lo) - self.origin) / self.resolution).astype(int)
        cell_hi = np.floor((np.asarray(hi) - self.origin) / self.resolution).astype(int)
        if cell_lo.min() >= 0 and cell_hi[0] < w and cell_hi[1] < h:
            return (0, 0)
        margin = int(np.ceil(self.grow_margin / self.resolution))
        add_lo = np.where(cell_lo < 0, -cell_lo + margin, 0)
        add_hi = np.where(cell_hi >= np.array([w, h]), cell_hi - np.array([w, h]) + 1 + margin, 0)
        new_w, new_h = w + add_lo[0] + add_hi[0], h + add_lo[1] + add_hi[1]
        for name in ('logodds', 'hits', 'visits', 'hit_w', 'hit_x', 'hit_y'):
            old = getattr(self, name)
            new = np.zeros((new_h, new_w), dtype=old.dtype)
            new[add_lo[1]:add_lo[1] + h, add_lo[0]:add_lo[0] + w] = old
            setattr(self, name, new)
        self.origin = self.origin - add_lo * self.resolution
        return (int(add_lo[0]), int(add_lo[1]))

    def integrate(self, sensor_xy, endpoints, hit):
        """Add one scan: beams from sensor_xy (2,) [m] to endpoints (B, 2) [m], hit (B,) bool.

        A beam with hit=True ended on an obstacle in its end cell; hit=False (no return, or beyond
        maxUrange) clears its cells up to and including the end cell. Returns the touched cell window
        (i0, j0, i1, j1), exclusive upper bounds, or None for an empty scan. Grows the grid as needed.
        """
        sensor_xy = np.asarray(sensor_xy, dtype=float).reshape(2)
        endpoints = np.asarray(endpoints, dtype=float).reshape(-1, 2)
        hit = np.asarray(hit, dtype=bool).reshape(-1)
        if hit.size != endpoints.shape[0]:
            raise ValueError(f'hit has {hit.size} entries for {endpoints.shape[0]} endpoints')
        ok = np.isfinite(endpoints).all(axis=1)
        endpoints, hit = endpoints[ok], hit[ok]
        if endpoints.shape[0] == 0 or not np.isfinite(sensor_xy).all():
            return None
        lo = np.minimum(endpoints.min(axis=0), sensor_xy)
        hi = np.maximum(endpoints.max(axis=0), sensor_xy)
        self.ensure_contains(lo, hi)
        h, w = self.shape

        # all samples of all beams at once: beam b has n_b samples at t = k / n_b, k = 0 .. n_b - 1,
        # in the window of cells the scan covers (local indices)
        start = (sensor_xy - self.origin) / self.resolution            # [cells]
        end = (endpoints - self.origin) / self.resolution               # (B, 2)
        i0, j0 = np.floor(np.minimum(end.min(axis=0), start)).astype(np.int64)
        i1, j1 = np.floor(np.maximum(end.max(axis=0), start)).astype(np.int64) + 1
        i0, j0, i1, j1 = max(i0, 0), max(j0, 0), min(i1, w), min(j1, h)
        ww, hh = i1 - i0, j1 - j0
        du = end[:, 0] - start[0]
        dv = end[:, 1] - start[1]
        length = np.hypot(du, dv)
        n = np.ceil(length / self.step).astype(np.int64) + 1
        beam = np.repeat(np.arange(n.size), n)
        t = (np.arange(beam.size) - np.repeat(np.cumsum(n) - n, n)) / n[beam]
        ci = np.clip(np.floor(start[0] - i0 + du[beam] * t).astype(np.int64), 0, ww - 1)
        cj = np.clip(np.floor(start[1] - j0 + dv[beam] * t).astype(np.int64), 0, hh - 1)
        lin = cj * ww + ci
        ei = np.clip(np.floor(end[:, 0]).astype(np.int64) - i0, 0, ww - 1)
        ej = np.clip(np.floor(end[:, 1]).astype(np.int64) - j0, 0, hh - 1)
        end_lin = ej * ww + ei
        keep = np.empty(lin.size, dtype=bool)
        keep[0] = True
        keep[1:] = (lin[1:] != lin[:-1]) | (beam[1:] != beam[:-1])      # first sample per cell per beam
        keep &= lin != end_lin[beam]                                    # end cells handled below
        free_lin = np.concatenate([lin[keep], end_lin[~hit]])
        hit_lin = end_lin[hit]

        free_count = np.bincount(free_lin, minlength=hh * ww).reshape(hh, ww)
        hit_count = np.bincount(hit_lin, minlength=hh * ww).reshape(hh, ww)
        win = (slice(j0, j1), slice(i0, i1))
        lo_update = free_count * self.lo_free + hit_count * self.lo_occ
        np.clip(self.logodds[win] + lo_update, self.lo_min, self.lo_max, out=self.logodds[win])
        self.hits[win] += hit_count.astype(np.int32)
        self.visits[win] += (free_count + hit_count).astype(np.int32)
        hit_xy = endpoints[hit]
        weight = 1.0 / np.maximum(length[hit] * self.resolution, 1.0) ** 2   # far hits are less precise
        glob = (ej[hit] + j0) * w + (ei[hit] + i0)
        for name, value in (('hit_w', weight), ('hit_x', weight * hit_xy[:, 0]), ('hit_y', weight * hit_xy[:, 1])):
            np.add.at(getattr(self, name).reshape(-1), glob, value)
        return int(i0), int(j0), int(i1), int(j1)

    def hit_means(self):
        """(x (H, W), y (H, W)) [m]: mean hit endpoint of each cell (the cell centre where it has no hit)."""
        xc, yc = self.cell_centres()
        n = np.where(self.hits > 0, self.hit_w, 1.0)
        has = self.hits > 0
        return (np.where(has, self.hit_x / n, xc[None, :]), np.where(has, self.hit_y / n, yc[:, None]))

    def probability(self):
        """(H, W) float: occupancy probability 1 / (1 + exp(-logodds))."""
        return 1.0 / (1.0 + np.exp(-self.logodds.astype(float)))

    def walls(self, lo_wall=0.0):
        """(H, W) bool: cells whose log-odds exceed lo_wall."""
        return self.logodds > lo_wall

    def to_occupancy_map(self, occ_thresh=0.25):
        """OccupancyMap (gmapping's rule): unknown if never visited, 100 if hits / visits > occ_thresh, else 0."""
        data = np.full(self.shape, UNKNOWN, dtype=np.int8)
        seen = self.visits > 0
        ratio = np.zeros(self.shape)
        np.divide(self.hits, self.visits, out=ratio, where=seen)
        data[seen] = FREE
        data[seen & (ratio > occ_thresh)] = OCCUPIED
        return OccupancyMap(data, self.resolution, (float(self.origin[0]), float(self.origin[1]), 0.0))
