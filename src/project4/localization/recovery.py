"""Recovery from localization failure (Augmented MCL, Probabilistic Robotics Table 8.3) and uniform poses.

The filter tracks a slow and a fast exponential average of the mean measurement likelihood w_avg:
    w_slow += alpha_slow (w_avg - w_slow),  w_fast += alpha_fast (w_avg - w_fast)
(the first update sets both to w_avg, as amcl). At resampling every new sample is a uniform random
free-space pose with probability max(0, 1 - w_fast / w_slow). amcl restarts both averages after every
resampling that injected poses ("to avoid spiralling off into complete randomness"), which makes its
recovery a single small injection per drop of the likelihood: a kidnapped filter whose wrong cloud
settles never recovers. We follow the book (no restart) by default; `reset_after_injection = True`
gives amcl's rule. The averages are kept as logarithms so that the product-of-beams model cannot
underflow them.

w_avg here is the weighted mean likelihood sum_i w_i p_i (normalized prior weights w_i), the book's
(1/M) sum p_i after resampling; amcl divides once more by the particle count, which makes its w_avg
jump when KLD-sampling changes that count.
"""
import numpy as np

from project4.geometry import wrap_angle


class RecoveryAverages:
    """w_slow / w_fast of Augmented MCL, in log space."""

    reset_after_injection = False   # True: amcl's restart of both averages after an injection

    def __init__(self, alpha_slow, alpha_fast):
        self.alpha_slow = float(alpha_slow)
        self.alpha_fast = float(alpha_fast)
        self.reset()

    def reset(self):
        """Forget both averages (the next update re-seeds them)."""
        self.log_w_slow = None
        self.log_w_fast = None

    def update(self, log_w_avg):
        """Feed log(w_avg) of one sensor update."""
        if not np.isfinite(log_w_avg):
            return
        if self.log_w_slow is None:
            self.log_w_slow = self.log_w_fast = float(log_w_avg)
            return
        self.log_w_slow = _blend(self.log_w_slow, log_w_avg, self.alpha_slow)
        self.log_w_fast = _blend(self.log_w_fast, log_w_avg, self.alpha_fast)

    @property
    def random_fraction(self):
        """max(0, 1 - w_fast / w_slow): the probability that a resampled particle is a random pose."""
        if self.log_w_slow is None or self.alpha_slow <= 0.0 or self.alpha_fast <= 0.0:
            return 0.0
        return float(max(0.0, 1.0 - np.exp(self.log_w_fast - self.log_w_slow)))


def _blend(log_a, log_b, alpha):
    """log((1 - alpha) a + alpha b)."""
    if alpha <= 0.0:
        return log_a
    if alpha >= 1.0:
        return float(log_b)
    return float(np.logaddexp(np.log1p(-alpha) + log_a, np.log(alpha) + log_b))


class FreeSpaceSampler:
    """Uniform random poses over the known-free cells of a map (position uniform inside the cell)."""

    def __init__(self, occupancy_map):
        self.map = occupancy_map
        j, i = np.nonzero(occupancy_map.free)
        self._i = i
        self._j = j
        if i.size == 0:
            raise ValueError('the map has no free cell to draw poses from')

    @property
    def n_free(self):
        return int(self._i.size)

    def sample(self, n, rng):
        """(n, 3) poses: a random free cell, a uniform point inside it, a uniform yaw in [-pi, pi)."""
        k = rng.integers(0, self._i.size, size=n)
        u = self._i[k] + rng.random(n)
        v = self._j[k] + rng.random(n)
        x, y = self.map.map_to_world(u, v)
        yaw = self.map.origin[2] + rng.uniform(-np.pi, np.pi, size=n)
        return np.stack([x, y, wrap_angle(yaw)], axis=-1)
