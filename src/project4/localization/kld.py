"""KLD-sampling (Fox 2003, "Adapting the sample size in particle filters through KLD-sampling").

Poses fall into histogram bins of 0.5 m x 0.5 m x 10 deg (amcl's kd-tree cell size); the yaw is
wrapped to [-pi, pi) first, so yaws near +pi and -pi are neighbouring bins (36 of them). With k
occupied bins, the number of samples that keeps the KL divergence between the sample-based and the
true distribution below err with probability 1 - delta is

    n = (k - 1) / (2 err) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3

with z the upper 1 - delta quantile of the standard normal (amcl's kld_z is used as z directly).
Samples are drawn one at a time and drawing stops as soon as the count exceeds the bound for the bins
occupied so far (amcl's pf_update_resample); `adaptive_count` does that for a whole batch at once.
"""
import functools

import numpy as np

from project4.geometry import wrap_angle

BIN_SIZE = (0.5, 0.5, np.deg2rad(10.0))  # [m, m, rad]
_OFFSET = 1 << 20                         # bin index offset for packing into one int64
_BITS = 21


def kld_sample_bound(k, err, z):
    """Fox's bound n(k) (float, not rounded) for k >= 2 occupied bins; 0 for k <= 1. k may be an array."""
    k = np.asarray(k, dtype=np.float64)
    km1 = np.maximum(k - 1.0, 1.0)
    b = 2.0 / (9.0 * km1)
    n = km1 / (2.0 * err) * (1.0 - b + np.sqrt(b) * z) ** 3
    return np.where(k > 1, n, 0.0)


def resample_limit(k, err, z, min_particles, max_particles):
    """ceil(n(k)) clamped to [min_particles, max_particles] (amcl's pf_resample_limit; k <= 1 -> min)."""
    n = np.ceil(kld_sample_bound(k, err, z))
    return np.clip(n, min_particles, max_particles).astype(np.int64)


def n_angle_bins(bin_size=BIN_SIZE):
    """Number of yaw bins over [-pi, pi)."""
    return int(np.ceil(2.0 * np.pi / bin_size[2] - 1e-9))


def bin_keys(poses, bin_size=BIN_SIZE):
    """(N, 3) int64 histogram bin indices of poses (N, 3); yaw wrapped to [-pi, pi) before binning."""
    p = np.asarray(poses, dtype=np.float64)
    keys = np.empty(p.shape, dtype=np.int64)
    keys[:, 0] = np.floor(p[:, 0] / bin_size[0])
    keys[:, 1] = np.floor(p[:, 1] / bin_size[1])
    na = n_angle_bins(bin_size)
    keys[:, 2] = np.floor((wrap_angle(p[:, 2]) + np.pi) / bin_size[2]).astype(np.int64) % na
    return keys


def pack_keys(keys):
    """(N, 3) bin indices -> (N,) int64, one integer per bin (for unique / searchsorted)."""
    k = np.asarray(keys, dtype=np.int64)
    return (((k[:, 0] + _OFFSET) << (2 * _BITS)) | ((k[:, 1] + _OFFSET) << _BITS) | (k[:, 2] + _OFFSET))


def unpack_keys(packed):
    """Inverse of pack_keys: (N,) -> (N, 3)."""
    p = np.asarray(packed, dtype=np.int64)
    mask = (1 << _BITS) - 1
    return np.stack([((p >> (2 * _BITS)) & mask) - _OFFSET, ((p >> _BITS) & mask) - _OFFSET,
                     (p & mask) - _OFFSET], axis=-1)


def occupied_bins(poses, bin_size=BIN_SIZE):
    """Number of distinct histogram bins occupied by poses (N, 3)."""
    return int(np.unique(pack_keys(bin_keys(poses, bin_size))).size)


@functools.lru_cache(maxsize=16)
def _limit_table(size, err, z, min_particles, max_particles):
    """resample_limit(k) for k = 0 .. size - 1 (read-only)."""
    t = resample_limit(np.arange(size), err, z, min_particles, max_particles)
    t.setflags(write=False)
    return t


def adaptive_count(poses, err, z, min_particles, max_particles, bin_size=BIN_SIZE, order=None):
    """How many of poses (M, 3), taken in order, amcl's KLD loop keeps: the first c with c > limit(k_c).

    k_c is the number of bins occupied by the first c poses; M if the bound is never exceeded. order (M,)
    int: the poses are poses[order] (gathered only as far as the loop goes). The bound never stops the loop
    before min_particles, and k_c depends only on the first c poses: the loop is run on a prefix first (a
    little over min_particles poses) and on all of them only if it does not stop there.
    """
    m = len(poses) if order is None else len(order)
    if m == 0:
        return 0
    prefix = min(m, int(min_particles) + max(64, int(min_particles) // 4))
    while True:
        head = poses[:prefix] if order is None else poses[order[:prefix]]
        packed = pack_keys(bin_keys(head, bin_size))
        _, first = np.unique(packed, return_index=True)
        new = np.zeros(prefix, dtype=np.int64)
        new[first] = 1
        k = np.cumsum(new)
        limit = _limit_table(int(k[-1]) + 1, float(err), float(z), int(min_particles), int(max_particles))[k]
        over = np.flatnonzero(np.arange(1, prefix + 1) > limit)
        if over.size:
            return int(over[0] + 1)
        if prefix == m:
            return m
        prefix = min(m, 4 * prefix)
