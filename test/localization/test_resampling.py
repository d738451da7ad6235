"""Resampling is unbiased: counts follow the weights (chi-square, seeded) and their mean is n * w."""
import numpy as np
import pytest
from scipy import stats

from project4.localization.resampling import effective_sample_size, stratified_resample, systematic_resample
from project4.testing import seeded_rng

W = np.array([0.05, 0.3, 0.01, 0.14, 0.25, 0.25])


@pytest.mark.parametrize('fn', [systematic_resample, stratified_resample])
def test_counts_follow_weights(fn):
    rng = seeded_rng(42)
    n = 2000
    total = np.zeros(W.size)
    for _ in range(200):
        counts = np.bincount(fn(W, n, rng), minlength=W.size)
        assert counts.sum() == n
        total += counts
    expected = W * n * 200
    chi2 = ((total - expected) ** 2 / expected).sum()
    assert stats.chi2.sf(chi2, W.size - 1) > 0.01
    assert np.allclose(total / (n * 200), W, atol=2e-3)


def test_systematic_counts_are_within_one_of_n_w():
    rng = seeded_rng(1)
    counts = np.bincount(systematic_resample(W, 1000, rng), minlength=W.size)
    assert np.all(np.abs(counts - 1000 * W) < 1 + 1e-9)


def test_zero_weight_never_drawn_and_neff():
    rng = seeded_rng(0)
    w = np.array([0.0, 1.0, 0.0, 1.0])
    assert set(systematic_resample(w, 500, rng)) <= {1, 3}
    assert effective_sample_size(w) == pytest.approx(2.0)
    assert effective_sample_size(np.ones(10)) == pytest.approx(10.0)
