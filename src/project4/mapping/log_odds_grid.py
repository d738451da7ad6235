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

Many scans at once (add_scans, for rebuilding the map after a loop closure moved keyframes): the beams
of chunks of scans are traced together into one np.bincount, and a scan can be removed again (sign=-1):
hits, visits and the hit sums are counts and sums, so adding K scans gives exactly what K calls of
integrate give, and removing a scan exactly undoes adding it. Log-odds cannot be un-clamped, so there the
log-odds of the cells the added or removed beams cross are set from the counts: clamp(hits * lo_occ + (visits - hits) * lo_free)
(the clamp of the sum, not integrate's clamp after every scan: a cell is a wall when hits / visits >
-lo_free / (lo_occ - lo_free), 0.32 with the defaults, like gmapping's occ_thresh rule; the sequential
clamp instead lets the newest scans override an old wall, e.g. a person who walked away).
Cells are computed in a frame fixed at the grid's creation (plus the whole-cell shift of growth), so a
scan traced before and after the grid grew covers the same cells.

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
        self._anchor = self.origin.copy()                    # the origin at creation: cells are traced from it
        self._shift = np.zeros(2, dtype=np.int64)            # whole cells the grid grew by below/left of it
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
        self._shift = self._shift + add_lo.astype(np.int64)
        self.origin = self._anchor - self._shift * self.resolution
        return (int(add_lo[0]), int(add_lo[1]))

    def _cells(self, xy):
        """Points (..., 2) [m] -> float cell coordinates (..., 2) in the creation frame (add self._shift for cells)."""
        return (xy - self._anchor) / self.resolution

    def _trace(self, start, end, hit):
        """Beams from start (B, 2) to end (B, 2) [creation-frame cells], hit (B,) bool.

        Returns (free_i, free_j, hit_i, hit_j, length): the grid cells (i, j) each beam crosses once (its end
        cell included when it has no hit), the end cells of the hits, and the beam lengths (B,) [cells].
        Every beam has n samples at t = k / n, k = 0 .. n - 1 (n = ceil(length / step) + 1); the grid must
        already contain every beam.
        """
        h, w = self.shape
        si, sj = self._shift
        du = end[:, 0] - start[:, 0]
        dv = end[:, 1] - start[:, 1]
        length = np.hypot(du, dv)
        n = np.ceil(length / self.step).astype(np.int64) + 1
        beam = np.repeat(np.arange(n.size), n)
        t = (np.arange(beam.size) - np.repeat(np.cumsum(n) - n, n)) / n[beam]
        ci = np.clip(np.floor(start[beam, 0] + du[beam] * t).astype(np.int64) + si, 0, w - 1)
        cj = np.clip(np.floor(start[beam, 1] + dv[beam] * t).astype(np.int64) + sj, 0, h - 1)
        lin = cj * w + ci
        ei = np.clip(np.floor(end[:, 0]).astype(np.int64) + si, 0, w - 1)
        ej = np.clip(np.floor(end[:, 1]).astype(np.int64) + sj, 0, h - 1)
        end_lin = ej * w + ei
        keep = np.empty(lin.size, dtype=bool)
        keep[:1] = True
        keep[1:] = (lin[1:] != lin[:-1]) | (beam[1:] != beam[:-1])      # first sample per cell per beam
        keep &= lin != end_lin[beam]                                    # end cells handled below
        free_i = np.concatenate([ci[keep], ei[~hit]])
        free_j = np.concatenate([cj[keep], ej[~hit]])
        return free_i, free_j, ei[hit], ej[hit], length

    def _count(self, free_i, free_j, hit_i, hit_j, hit_xy, weight, sign):
        """Add (sign +1) or subtract (-1) the counts and hit sums of traced cells; returns (window, free_count,
        hit_count) with window (i0, j0, i1, j1) the cells' bounding box (exclusive ends) and the counts (hh, ww)."""
        i0 = int(min(free_i.min(initial=self.shape[1]), hit_i.min(initial=self.shape[1])))
        j0 = int(min(free_j.min(initial=self.shape[0]), hit_j.min(initial=self.shape[0])))
        i1 = int(max(free_i.max(initial=-1), hit_i.max(initial=-1))) + 1
        j1 = int(max(free_j.max(initial=-1), hit_j.max(initial=-1))) + 1
        ww, hh = i1 - i0, j1 - j0
        free_count = np.bincount((free_j - j0) * ww + (free_i - i0), minlength=hh * ww).reshape(hh, ww)
        hit_lin = (hit_j - j0) * ww + (hit_i - i0)
        hit_count = np.bincount(hit_lin, minlength=hh * ww).reshape(hh, ww)
        win = (slice(j0, j1), slice(i0, i1))
        self.hits[win] += (sign * hit_count).astype(np.int32)
        self.visits[win] += (sign * (free_count + hit_count)).astype(np.int32)
        cells, inverse = np.unique(hit_j * self.shape[1] + hit_i, return_inverse=True)
        for name, value in (('hit_w', weight), ('hit_x', weight * hit_xy[:, 0]), ('hit_y', weight * hit_xy[:, 1])):
            getattr(self, name).reshape(-1)[cells] += sign * np.bincount(inverse.reshape(-1), weights=value,
                                                                         minlength=cells.size)
        return (i0, j0, i1, j1), free_count, hit_count

    def _hit_weight(self, length):
        """Weight (B,) of hits with beam lengths (B,) [cells]: 1 / max(range [m], 1 m)^2 (far hits are less precise)."""
        return 1.0 / np.maximum(length * self.resolution, 1.0) ** 2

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
        start = np.broadcast_to(self._cells(sensor_xy), endpoints.shape)
        free_i, free_j, hit_i, hit_j, length = self._trace(start, self._cells(endpoints), hit)
        window, free_count, hit_count = self._count(free_i, free_j, hit_i, hit_j, endpoints[hit],
                                                    self._hit_weight(length[hit]), 1)
        i0, j0, i1, j1 = window
        win = (slice(j0, j1), slice(i0, i1))
        lo_update = free_count * self.lo_free + hit_count * self.lo_occ
        np.clip(self.logodds[win] + lo_update, self.lo_min, self.lo_max, out=self.logodds[win])
        return window

    def add_scans(self, sensors, endpoints, hits, sign=1, max_samples=1_000_000):
        """Add (sign=1) or remove (sign=-1) many scans: sensors (K, 2) [m], endpoints: K arrays (B_k, 2) [m],
        hits: K arrays (B_k,) bool, all in the grid's frame.

        Traces chunks of consecutive scans (about max_samples beam samples each) in one pass each. Hits,
        visits and hit sums change exactly as K calls of integrate would change them (removal: exactly back);
        the log-odds of the cells they cross are then set from the counts (relog). Grows the grid as needed
        (when adding). Returns the list of changed windows (i0, j0, i1, j1), exclusive ends.
        """
        if sign not in (1, -1):
            raise ValueError(f'sign must be 1 or -1, got {sign!r}')
        sensors = np.asarray(sensors, dtype=float).reshape(-1, 2)
        if len(endpoints) != sensors.shape[0] or len(hits) != sensors.shape[0]:
            raise ValueError(f'{sensors.shape[0]} sensors, {len(endpoints)} endpoint arrays, {len(hits)} hit arrays')
        scans = []
        for s, e, hmask in zip(sensors, endpoints, hits):
            e = np.asarray(e, dtype=float).reshape(-1, 2)
            hmask = np.asarray(hmask, dtype=bool).reshape(-1)
            if hmask.size != e.shape[0]:
                raise ValueError(f'hit has {hmask.size} entries for {e.shape[0]} endpoints')
            ok = np.isfinite(e).all(axis=1)
            if ok.any() and np.isfinite(s).all():
                scans.append((s, e[ok], hmask[ok]))
        if not scans:
            return []
        if sign > 0:
            self.reserve([s for s, _, _ in scans], [e for _, e, _ in scans])
        # chunks of scans by their number of beam samples
        samples = np.array([np.sum(np.hypot(*(e - s).T)) / (self.resolution * self.step) + e.shape[0]
                            for s, e, _ in scans])
        chunk = np.floor(np.cumsum(samples) / max_samples).astype(np.int64)
        windows = []
        for c in np.unique(chunk):
            part = [scans[k] for k in np.flatnonzero(chunk == c)]
            ends = np.concatenate([e for _, e, _ in part])
            hit = np.concatenate([hm for _, _, hm in part])
            start = np.repeat(self._cells(np.array([s for s, _, _ in part])), [e.shape[0] for _, e, _ in part], axis=0)
            free_i, free_j, hit_i, hit_j, length = self._trace(start, self._cells(ends), hit)
            window, free_count, hit_count = self._count(free_i, free_j, hit_i, hit_j, ends[hit],
                                                        self._hit_weight(length[hit]), sign)
            self.relog(window, (free_count + hit_count) > 0)
            windows.append(window)
        return windows

    def reserve(self, sensors, endpoints):
        """Grow the grid so the beams from sensors (K, 2) [m] to endpoints (K arrays (B_k, 2) [m]) fit (before a
        removal whose windows must stay valid while the matching addition grows the grid)."""
        pts = [np.vstack([np.reshape(s, (1, 2)), np.reshape(e, (-1, 2))]) for s, e in zip(sensors, endpoints)]
        pts = np.vstack(pts) if pts else np.zeros((0, 2))
        pts = pts[np.isfinite(pts).all(axis=1)]
        if pts.shape[0]:
            self.ensure_contains(pts.min(axis=0), pts.max(axis=0))

    def clear(self):
        """Empty every cell (the grid keeps its size and frame)."""
        for name in ('logodds', 'hits', 'visits', 'hit_w', 'hit_x', 'hit_y'):
            getattr(self, name)[:] = 0

    def relog(self, window=None, touched=None):
        """Set the log-odds in window (i0, j0, i1, j1) (None: everywhere) from the counts:
        clamp(hits * lo_occ + (visits - hits) * lo_free), only in the cells where touched (window-shaped bool;
        None: all); cells without hits get empty hit sums."""
        i0, j0, i1, j1 = window if window is not None else (0, 0, self.shape[1], self.shape[0])
        win = (slice(j0, j1), slice(i0, i1))
        hits = self.hits[win]
        value = np.clip(hits * self.lo_occ + (self.visits[win] - hits) * self.lo_free, self.lo_min, self.lo_max)
        if touched is None:
            touched = np.ones(hits.shape, dtype=bool)
        self.logodds[win][touched] = value[touched]
        none = touched & (hits <= 0)
        for name in ('hit_w', 'hit_x', 'hit_y'):
            getattr(self, name)[win][none] = 0.0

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
