"""amcl's `beam` laser model (Thrun et al., Probabilistic Robotics, Table 6.1; amcl_laser.cpp BeamModel).

For each beam the expected range z* is ray cast on the map from the particle's laser pose (occupied
and unknown cells stop a ray, as amcl's map_calc_range); with z the measured range and
d = z - z*:
    pz = z_hit * exp(-d^2 / (2 sigma_hit^2))
       + z_short * lambda_short * exp(-lambda_short * z)   if d < 0
       + z_max                                               if z == range_max
       + z_rand / range_max                                  if z < range_max
and the beams combine as amcl does: p = 1 + sum_k pz_k^3. NaN readings count as max-range readings.
Returns log p (N,), and as the fit the mean log pz over the beams. Costs one ray cast per particle x beam:
slower than the likelihood field.
"""
import numpy as np

from project4.localization.raycast import GridRayCaster


class BeamModel:
    """`log_likelihood(particles, beams, laser_pose, converged=False)` -> (N,) log p (see module doc)."""

    name = 'beam'

    def __init__(self, occupancy_map, z_hit, z_short, z_max, z_rand, sigma_hit, lambda_short):
        self.map = occupancy_map
        self.z_hit, self.z_short, self.z_max, self.z_rand = map(float, (z_hit, z_short, z_max, z_rand))
        self.sigma_hit = float(sigma_hit)
        self.lambda_short = float(lambda_short)
        self.caster = GridRayCaster(occupancy_map, unknown_blocks=True)

    @classmethod
    def from_config(cls, occupancy_map, config, **options):
        return cls(occupancy_map, config.laser_z_hit, config.laser_z_short, config.laser_z_max,
                   config.laser_z_rand, config.laser_sigma_hit, config.laser_lambda_short, **options)

    def beam_pz(self, z, z_expected, range_max):
        """Per-beam pz for measured z and expected z_expected (same shapes) [m]."""
        z = np.where(np.isfinite(z), z, range_max)
        d = z - z_expected
        pz = self.z_hit * np.exp(-d * d / (2.0 * self.sigma_hit ** 2))
        pz = pz + np.where(d < 0, self.z_short * self.lambda_short * np.exp(-self.lambda_short * z), 0.0)
        at_max = z >= range_max
        pz = pz + np.where(at_max, self.z_max, self.z_rand / range_max)
        return pz

    def log_likelihood(self, particles, beams, laser_pose, converged=False):
        return self.log_likelihood_and_fit(particles, beams, laser_pose, converged, fit=False)[0]

    def log_likelihood_and_fit(self, particles, beams, laser_pose, converged=False, fit=True):
        """(log p (N,), fit (N,) or None): fit = mean over the beams of log pz_k, the per-beam log-likelihood
        the filter's recovery signal and lost regime use (as the likelihood field's)."""
        pz = self._pz(particles, beams, laser_pose)
        return np.log1p((pz ** 3).sum(axis=1)), (np.log(pz).mean(axis=1) if fit else None)

    def mean_log_likelihood(self, particles, beams, laser_pose):
        """(N,) the fit alone."""
        return np.log(self._pz(particles, beams, laser_pose)).mean(axis=1)

    def _pz(self, particles, beams, laser_pose):
        """(N, B) pz of every beam from every particle's laser pose."""
        p = np.asarray(particles, dtype=np.float64)
        lp = np.asarray(laser_pose, dtype=np.float64)
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        lx = p[:, 0] + c * lp[0] - s * lp[1]
        ly = p[:, 1] + s * lp[0] + c * lp[1]
        angles = (p[:, 2] + lp[2])[:, None] + beams.bearings[None, :]
        expected = self.caster.cast(lx[:, None], ly[:, None], angles, beams.range_max)
        return self.beam_pz(beams.ranges[None, :], expected, beams.range_max)
