"""Resampling of weighted particle sets (Thrun et al., Probabilistic Robotics, Table 4.4)."""
import numpy as np


def effective_sample_size(weights):
    """N_eff = 1 / sum(w^2) of normalized weights (N,)."""
    w = np.asarray(weights, dtype=float)
    w = w / w.sum()
    return 1.0 / np.dot(w, w)


def systematic_resample(weights, n, rng):
    """Indices (n,) drawn by low-variance (systematic) resampling: one random offset, n even strata."""
    cdf = np.cumsum(np.asarray(weights, dtype=float))
    cdf /= cdf[-1]
    positions = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(cdf, positions, side='right'), len(cdf) - 1)


def stratified_resample(weights, n, rng):
    """Indices (n,) drawn by stratified resampling: one independent draw in each of n even strata."""
    cdf = np.cumsum(np.asarray(weights, dtype=float))
    cdf /= cdf[-1]
    positions = (rng.random(n) + np.arange(n)) / n
    return np.minimum(np.searchsorted(cdf, positions, side='right'), len(cdf) - 1)
