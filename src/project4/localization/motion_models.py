"""Odometry motion models: sample_motion_model_odometry (Thrun et al., Probabilistic Robotics, Table 5.6).

All four of ROS amcl's models (amcl_odom.cpp), vectorized over particles. The odometry increment is
given as two odometry poses (x, y, theta) in the odom frame; particles are (N, 3) poses in the map frame.

- `diff`, `omni`: amcl's original models, which pass alpha-weighted *variances* to the Gaussian sampler
  as if they were standard deviations (amcl issue #20); kept for compatibility with tuned launch files.
- `diff-corrected`, `omni-corrected`: the fixed models, standard deviation = sqrt(variance) as in the
  book, so their alphas are much smaller (the course uses diff-corrected with alphas ~0.01).

The diff models treat backward motion like forward motion for the noise (rotations near pi count as
near 0), as amcl does.
"""
import math

import numpy as np

from project4.geometry import wrap_angle


class OdometryModel:
    """A motion model: `sample(particles, odom_old, odom_new, rng)` -> moved particles (N, 3)."""

    name = ''

    def __init__(self, alpha1, alpha2, alpha3, alpha4, alpha5=0.0):
        self.alphas = (float(alpha1), float(alpha2), float(alpha3), float(alpha4), float(alpha5))

    @classmethod
    def from_config(cls, config):
        """The model with config's odom_alpha1..5."""
        return cls(config.odom_alpha1, config.odom_alpha2, config.odom_alpha3, config.odom_alpha4,
                   config.odom_alpha5)

    def stddevs(self, odom_old, odom_new):
        """The three noise values the model passes to its Gaussian sampler for this increment."""
        raise NotImplementedError

    def sample(self, particles, odom_old, odom_new, rng):
        """Particles (N, 3) moved by the increment odom_old -> odom_new, each with its own sampled noise."""
        raise NotImplementedError


def _increment(odom_old, odom_new):
    old = np.asarray(odom_old, dtype=float)
    new = np.asarray(odom_new, dtype=float)
    delta = new - old
    delta[2] = wrap_angle(delta[2])
    return old, delta


def _wrap(a):
    """wrap_angle of one float, on Python floats (same formula)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _diff_terms(odom_old, odom_new):
    """(rot1, trans, rot2, rot1_noise, rot2_noise) of the rotate-translate-rotate decomposition."""
    ox, oy, oa = (float(v) for v in odom_old)
    nx, ny, na = (float(v) for v in odom_new)
    dx, dy, da = nx - ox, ny - oy, _wrap(na - oa)
    trans = math.hypot(dx, dy)
    # in-place rotation: no bearing from two (almost) equal positions
    rot1 = 0.0 if trans < 0.01 else _wrap(math.atan2(dy, dx) - oa)
    rot2 = _wrap(da - rot1)
    # backward motion gets the noise of forward motion
    rot1_noise = min(abs(rot1), abs(_wrap(rot1 - math.pi)))
    rot2_noise = min(abs(rot2), abs(_wrap(rot2 - math.pi)))
    return rot1, trans, rot2, rot1_noise, rot2_noise


class DiffModel(OdometryModel):
    """amcl's `diff` model (variance expressions used as standard deviations)."""

    name = 'diff'
    corrected = False

    def stddevs(self, odom_old, odom_new):
        """(sigma_rot1, sigma_trans, sigma_rot2) [rad, m, rad]."""
        _, trans, _, r1n, r2n = _diff_terms(odom_old, odom_new)
        return self._stddevs(trans, r1n, r2n)

    def _stddevs(self, trans, r1n, r2n):
        a1, a2, a3, a4, _ = self.alphas
        v_rot1 = a1 * r1n ** 2 + a2 * trans ** 2
        v_trans = a3 * trans ** 2 + a4 * r1n ** 2 + a4 * r2n ** 2
        v_rot2 = a1 * r2n ** 2 + a2 * trans ** 2
        s = np.array([v_rot1, v_trans, v_rot2])
        return np.sqrt(s) if self.corrected else s

    def sample(self, particles, odom_old, odom_new, rng):
        p = np.asarray(particles, dtype=float)
        rot1, trans, rot2, r1n, r2n = _diff_terms(odom_old, odom_new)
        s = self._stddevs(trans, r1n, r2n)
        n = p.shape[0]
        noise = rng.standard_normal((3, n)) * s[:, None]
        rot1_hat = rot1 - noise[0]
        trans_hat = trans - noise[1]
        rot2_hat = rot2 - noise[2]
        heading = p[:, 2] + rot1_hat
        out = np.empty_like(p)
        out[:, 0] = p[:, 0] + trans_hat * np.cos(heading)
        out[:, 1] = p[:, 1] + trans_hat * np.sin(heading)
        out[:, 2] = wrap_angle(heading + rot2_hat)
        return out


class DiffCorrectedModel(DiffModel):
    """amcl's `diff-corrected` model: Table 5.6 with standard deviations sqrt(alpha-weighted variances)."""

    name = 'diff-corrected'
    corrected = True


class OmniModel(OdometryModel):
    """amcl's `omni` model: translation along the odometry bearing, strafe across it, and rotation."""

    name = 'omni'
    corrected = False

    def stddevs(self, odom_old, odom_new):
        """(sigma_trans, sigma_rot, sigma_strafe) [m, rad, m]."""
        a1, a2, a3, a4, a5 = self.alphas
        _, d = _increment(odom_old, odom_new)
        trans2 = d[0] ** 2 + d[1] ** 2
        rot2 = d[2] ** 2
        s = np.array([a3 * trans2 + a1 * rot2, a4 * rot2 + a2 * trans2, a1 * rot2 + a5 * trans2])
        return np.sqrt(s) if self.corrected else s

    def sample(self, particles, odom_old, odom_new, rng):
        p = np.asarray(particles, dtype=float)
        old, d = _increment(odom_old, odom_new)
        trans = np.hypot(d[0], d[1])
        s = self.stddevs(odom_old, odom_new)
        n = p.shape[0]
        noise = rng.standard_normal((3, n)) * s[:, None]
        bearing = wrap_angle(np.arctan2(d[1], d[0]) - old[2]) + p[:, 2]
        c, sn = np.cos(bearing), np.sin(bearing)
        trans_hat = trans + noise[0]
        strafe_hat = noise[2]
        out = np.empty_like(p)
        out[:, 0] = p[:, 0] + trans_hat * c + strafe_hat * sn
        out[:, 1] = p[:, 1] + trans_hat * sn - strafe_hat * c
        out[:, 2] = wrap_angle(p[:, 2] + d[2] + noise[1])
        return out


class OmniCorrectedModel(OmniModel):
    """amcl's `omni-corrected` model (standard deviations = sqrt of the variances)."""

    name = 'omni-corrected'
    corrected = True


ODOM_MODELS = {
    'diff': DiffModel,
    'omni': OmniModel,
    'diff-corrected': DiffCorrectedModel,
    'omni-corrected': OmniCorrectedModel,
}


def make_odometry_model(config):
    """The model named by config.odom_model_type, with its alphas; ValueError for an unknown name."""
    try:
        cls = ODOM_MODELS[config.odom_model_type]
    except KeyError:
        raise ValueError(f'unknown odom_model_type {config.odom_model_type!r}, expected one of '
                         f'{", ".join(ODOM_MODELS)}') from None
    return cls.from_config(config)
