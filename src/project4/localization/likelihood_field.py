"""Likelihood-field laser models of ROS amcl (Thrun et al., Probabilistic Robotics, Table 6.3).

The distance field is computed once per map (`project4.maps.distance_to_obstacles`: Euclidean distance
from each cell centre to the nearest occupied cell centre, unknown cells are not obstacles, as amcl),
capped at laser_likelihood_max_dist. Deviation from amcl (`surface_only`, default): only occupied cells
that touch a non-occupied cell count, so that an endpoint inside a thick solid block is not a perfect
hit (with amcl's field, every pose beside the course's filled island "sees" walls wherever its beams
end inside the island, and global localization cannot tell the corridors apart).
Endpoints outside the map get the capped distance. A beam endpoint (x, y) falls in cell
(floor((x - ox) / res), floor((y - oy) / res)), whose centre is at origin + (i + 0.5, j + 0.5) * res
(ROS amcl rounds instead and so is half a cell off; not reproduced). With `bilinear`, the table is
interpolated between the four surrounding cell centres instead (4 gathers instead of 1).

Per beam, pz = z_hit * exp(-d^2 / (2 sigma_hit^2)) + z_rand / range_max, d the distance at the endpoint.
Beams at max range (or NaN) are skipped. Combination rules, as in amcl_laser.cpp:
- `likelihood_field`:      p = 1 + sum_k pz_k^3   (amcl's ad-hoc rule: robust, not a probability)
- `likelihood_field_prob`: p = prod_k pz_k, optionally with beam skipping (below).
Both per-cell tables (pz^3, log pz) are precomputed once per (map, range_max); an update is one
broadcast for the endpoints, one gather on the flattened table and a row sum (no exp per update).

Models return log p (N,) so that products of many beams cannot underflow.

Subdivision (ours, `subdivide`, AmclConfig.laser_field_subdivide): a beam ends on an obstacle's surface, the
edge of its occupied cell, but the field is 0 over the whole surface cell, so the best fit puts endpoints up
to one cell (5 cm) inside obstacles. With the lidar looking forwards (+-135 deg) the peak of the likelihood
at the true pose on the course track was biased +2.1 cm along the heading (std 1.9 cm, cross-track std
1.3 cm); the field computed on cells subdivided 4 x 4 gives +0.5 cm (std 1.2 cm; cross 0.3 cm). Costs
subdivide^2 the table memory, nothing per update.

Beam skipping (likelihood_field_prob, do_beamskip, only once the filter has converged): a beam is used
only if more than beam_skip_threshold of the particles see its endpoint within beam_skip_distance of an
obstacle; if at least beam_skip_error_threshold of all selected beams (max-range ones included) are
skipped, the filter has probably converged wrongly and every beam is used.
"""
import numpy as np

from scipy import ndimage

from project4.geometry import compose, inverse
from project4.maps import FREE, OCCUPIED, OccupancyMap, distance_to_obstacles


def obstacle_surface(occupancy_map):
    """The map with only the occupied cells that touch a non-occupied cell (8-neighbourhood) kept occupied.

    A beam cannot end inside a solid block: with the surface only, an endpoint deep inside a thick
    obstacle (the course's filled central island) is as far from a hit as it is from the surface. For
    walls one or two cells thick this is the map itself.
    """
    occ = occupancy_map.occupied
    open_cells = ndimage.binary_dilation(~occ, structure=np.ones((3, 3), dtype=bool), border_value=1)
    surface = occ & open_cells
    data = np.where(surface, OCCUPIED, FREE).astype(np.int8)
    return occupancy_map.with_data(data)


class LikelihoodFieldModel:
    """amcl's `likelihood_field` model on an OccupancyMap.

    `log_likelihood(particles, beams, laser_pose, converged=False)` -> (N,) float64 log p, with
    particles (N, 3) in the map (world) frame, `beams` from `project4.localization.beams.select_beams`
    and laser_pose (3,) the laser frame in the base frame.
    """

    name = 'likelihood_field'

    def __init__(self, occupancy_map, z_hit, z_rand, sigma_hit, max_dist, bilinear=False, surface_only=True,
                 subdivide=1):
        self.map = occupancy_map
        subdivide = int(subdivide)
        if subdivide < 1:
            raise ValueError(f'likelihood field subdivide must be >= 1, got {subdivide}')
        if subdivide > 1:
            # the field on cells 1/subdivide the size: the zero-distance band (the surface cells) shrinks from
            # a whole map cell inside the obstacle to 1/subdivide of it (see the module doc)
            occupancy_map = OccupancyMap(np.repeat(np.repeat(occupancy_map.data, subdivide, 0), subdivide, 1),
                                         occupancy_map.resolution / subdivide, tuple(occupancy_map.origin))
        self.subdivide = subdivide
        self.bilinear = bool(bilinear)
        self.surface_only = bool(surface_only)
        self.z_hit = float(z_hit)
        self.z_rand = float(z_rand)
        self.sigma_hit = float(sigma_hit)
        self.max_dist = float(max_dist)
        d = distance_to_obstacles(obstacle_surface(occupancy_map) if surface_only else occupancy_map,
                                  max_distance=self.max_dist)
        # one cell of padding all round holds the out-of-map value
        self.distance = np.pad(d, 1, constant_values=self.max_dist)
        self._hit = (self.z_hit * np.exp(-self.distance ** 2 / (2.0 * self.sigma_hit ** 2)))
        self._tables = {}
        ox, oy, yaw = occupancy_map.origin
        self._grid_pose = None if yaw == 0.0 else np.array([ox, oy, yaw])
        self._origin = np.array([ox, oy])
        self._inv_res = 1.0 / occupancy_map.resolution
        self._shape = self.distance.shape   # (H + 2, W + 2)

    @classmethod
    def from_config(cls, occupancy_map, config, **options):
        """The model with config's laser_* parameters; options: bilinear, surface_only."""
        options.setdefault('subdivide', config.laser_field_subdivide)
        return cls(occupancy_map, config.laser_z_hit, config.laser_z_rand, config.laser_sigma_hit,
                   config.laser_likelihood_max_dist, **options)

    def pz_table(self, range_max):
        """(H + 2, W + 2) float64 per-cell pz for a scan of this range_max (padded grid)."""
        return self._hit + self.z_rand / float(range_max)

    def _table(self, range_max):
        """Flat (padded) per-cell pz^3 table (a view of the pair table)."""
        return self._pair_table(range_max).real

    def _log_table(self, range_max):
        """Flat (padded) per-cell log pz table (a view of the pair table)."""
        return self._pair_table(range_max).imag

    def _pair_table(self, range_max):
        """The flat tables of pz^3 (real part) and log pz (imaginary part) side by side as one complex64
        array, so that one gather reads both."""
        key = ('pair', float(range_max))
        t = self._tables.get(key)
        if t is None:
            if len(self._tables) > 8:
                self._tables.clear()
            pz = self.pz_table(range_max).ravel()
            t = np.empty(pz.size, dtype=np.complex64)
            t.real = pz ** 3
            t.imag = np.log(pz)
            self._tables[key] = t
        return t

    def endpoint_coords(self, particles, ranges, bearings, laser_pose):
        """(u, v) (N, B) float32 endpoint coordinates in cells of the padded table (cell (i, j) spans [i, i+1)).

        One float32 matrix product for both: [u; v] = [[cos th, -sin th, u0]; [sin th, cos th, v0]] @
        [r cos b; r sin b; 1], th the laser's heading and (u0, v0) its origin per particle (float32 is ample:
        < 1e-4 cell at 2000 cells from the origin).
        """
        p = np.asarray(particles, dtype=np.float64)
        if self._grid_pose is not None:
            p = compose(inverse(self._grid_pose), p)
            origin = np.zeros(2)
        else:
            origin = self._origin
        lx, ly, la = (float(x) for x in np.asarray(laser_pose, dtype=np.float64))
        n = p.shape[0]
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        k = self._inv_res
        a = np.empty((2 * n, 3), dtype=np.float32)
        th = p[:, 2] + la
        ct, st = np.cos(th), np.sin(th)
        a[:n, 0] = ct
        a[:n, 1] = -st
        a[:n, 2] = (p[:, 0] - origin[0] + c * lx - s * ly) * k + 1.0   # laser origin in padded cells
        a[n:, 0] = st
        a[n:, 1] = ct
        a[n:, 2] = (p[:, 1] - origin[1] + s * lx + c * ly) * k + 1.0
        r = np.asarray(ranges, dtype=np.float64) * k
        b = np.asarray(bearings, dtype=np.float64)
        m = np.empty((3, r.size), dtype=np.float32)
        m[0] = r * np.cos(b)
        m[1] = r * np.sin(b)
        m[2] = 1.0
        uv = a @ m
        return uv[:n], uv[n:]

    def cells(self, u, v):
        """Flat indices into the padded table of the cells holding (u, v); outside points hit the padding."""
        h, w = self._shape
        # truncation == floor for u >= 0; u < 0 (outside, left/below) clips into the padding
        i = u.astype(np.int32)
        j = v.astype(np.int32)
        np.clip(i, 0, w - 1, out=i)
        np.clip(j, 0, h - 1, out=j)
        j *= w
        j += i
        return j

    def lookup(self, table, u, v):
        """Table values (N, B) at (u, v): the holding cell's (nearest) or bilinear between cell centres."""
        if not self.bilinear:
            return table[self.cells(u, v)]
        h, w = self._shape
        x = u - np.float32(0.5)          # cell centres at integer x
        y = v - np.float32(0.5)
        np.clip(x, 0.0, w - 1.001, out=x)
        np.clip(y, 0.0, h - 1.001, out=y)
        i = x.astype(np.int32)
        j = y.astype(np.int32)
        x -= i
        y -= j
        idx = j * w + i
        t00 = table[idx]
        t10 = table[idx + 1]
        idx += w
        t01 = table[idx]
        t11 = table[idx + 1]
        t00 += x * (t10 - t00)
        t01 += x * (t11 - t01)
        t00 += y * (t01 - t00)
        return t00

    @staticmethod
    def _used(beams):
        r = beams.ranges
        with np.errstate(invalid='ignore'):
            return np.isfinite(r) & (r < beams.range_max)

    def log_likelihood(self, particles, beams, laser_pose, converged=False):
        """(N,) log(1 + sum_k pz_k^3) over the beams that are not max-range or NaN."""
        return self.log_likelihood_and_fit(particles, beams, laser_pose, converged, fit=False)[0]

    def log_likelihood_and_fit(self, particles, beams, laser_pose, converged=False, fit=True):
        """(log p (N,) as log_likelihood, fit (N,) or None): fit = mean over the used beams of log pz_k.

        The fit (per-beam mean log-likelihood of the Gaussian-plus-random mixture) is what the filter's
        recovery and unconverged regime use (particle_filter.py); it shares the endpoint computation.
        With no usable beam both are zeros.
        """
        n = np.asarray(particles).shape[0]
        used = self._used(beams)
        if not used.any():
            return np.zeros(n), (np.zeros(n) if fit else None)
        u, v = self.endpoint_coords(particles, beams.ranges[used], beams.bearings[used], laser_pose)
        if self.bilinear:
            total = self.lookup(self._table(beams.range_max), u, v).sum(axis=1, dtype=np.float64)
            mean_log = None
            if fit:
                mean_log = self.lookup(self._log_table(beams.range_max), u, v).mean(axis=1, dtype=np.float64)
            return np.log1p(total), mean_log
        idx = self.cells(u, v)   # nearest cell: one index computation serves both tables
        if not fit:
            return np.log1p(self._table(beams.range_max)[idx].sum(axis=1, dtype=np.float64)), None
        # pz^3 and log pz side by side (complex64): one gather and one row sum give both
        both = np.take(self._pair_table(beams.range_max), idx).sum(axis=1, dtype=np.complex128)
        return np.log1p(both.real), both.imag / idx.shape[1]

    def mean_log_likelihood(self, particles, beams, laser_pose):
        """(N,) the fit alone (mean over the used beams of log pz_k; zeros with no usable beam)."""
        n = np.asarray(particles).shape[0]
        used = self._used(beams)
        if not used.any():
            return np.zeros(n)
        u, v = self.endpoint_coords(particles, beams.ranges[used], beams.bearings[used], laser_pose)
        return self.lookup(self._log_table(beams.range_max), u, v).mean(axis=1, dtype=np.float64)


class LikelihoodFieldProbModel(LikelihoodFieldModel):
    """amcl's `likelihood_field_prob` model: p = product of pz over beams, with optional beam skipping."""

    name = 'likelihood_field_prob'

    def __init__(self, occupancy_map, z_hit, z_rand, sigma_hit, max_dist, do_beamskip=False,
                 beam_skip_distance=0.5, beam_skip_threshold=0.3, beam_skip_error_threshold=0.9, bilinear=False,
                 surface_only=True, subdivide=1):
        super().__init__(occupancy_map, z_hit, z_rand, sigma_hit, max_dist, bilinear, surface_only, subdivide)
        self.do_beamskip = bool(do_beamskip)
        self.beam_skip_distance = float(beam_skip_distance)
        self.beam_skip_threshold = float(beam_skip_threshold)
        self.beam_skip_error_threshold = float(beam_skip_error_threshold)
        near = self.distance < self.beam_skip_distance
        near[[0, -1], :] = near[:, [0, -1]] = False   # an endpoint off the map never agrees (amcl)
        self._near = near.ravel()
        self.last_used_beams = None   # (B_valid,) bool mask of the last update (diagnostics)

    @classmethod
    def from_config(cls, occupancy_map, config, **options):
        options.setdefault('subdivide', config.laser_field_subdivide)
        return cls(occupancy_map, config.laser_z_hit, config.laser_z_rand, config.laser_sigma_hit,
                   config.laser_likelihood_max_dist, config.do_beamskip, config.beam_skip_distance,
                   config.beam_skip_threshold, config.beam_skip_error_threshold, **options)

    def _table(self, range_max):
        """Flat (padded) per-cell log pz table."""
        key = float(range_max)
        t = self._tables.get(key)
        if t is None:
            if len(self._tables) > 8:
                self._tables.clear()
            t = np.log(self.pz_table(key)).astype(np.float32).ravel()
            self._tables[key] = t
        return t

    _log_table = _table

    def log_likelihood(self, particles, beams, laser_pose, converged=False):
        """(N,) sum_k log pz_k, over the beams kept by beam skipping when it applies."""
        return self.log_likelihood_and_fit(particles, beams, laser_pose, converged, fit=False)[0]

    def log_likelihood_and_fit(self, particles, beams, laser_pose, converged=False, fit=True):
        """(log p (N,), fit (N,) or None): fit = mean log pz_k over every used beam (no beam skipping)."""
        n = np.asarray(particles).shape[0]
        used = self._used(beams)
        if not used.any():
            self.last_used_beams = used[used]
            return np.zeros(n), (np.zeros(n) if fit else None)
        u, v = self.endpoint_coords(particles, beams.ranges[used], beams.bearings[used], laser_pose)
        logpz = self.lookup(self._table(beams.range_max), u, v)
        keep = np.ones(u.shape[1], dtype=bool)
        if self.do_beamskip and converged:
            agree = self._near[self.cells(u, v)].mean(axis=0)
            keep = agree > self.beam_skip_threshold
            skipped = np.count_nonzero(~keep) + np.count_nonzero(~used)
            if skipped >= self.beam_skip_error_threshold * used.size:
                keep[:] = True
        self.last_used_beams = keep
        mean_log = logpz.mean(axis=1, dtype=np.float64) if fit else None
        return logpz[:, keep].sum(axis=1, dtype=np.float64), mean_log
