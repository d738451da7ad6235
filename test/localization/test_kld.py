import numpy as np
import pytest

from project4.localization.kld import (adaptive_count, bin_keys, kld_sample_bound, occupied_bins,
                                       resample_limit)
from project4.testing import seeded_rng


@pytest.mark.parametrize('k', [2, 3, 10, 57, 400])
@pytest.mark.parametrize('err, z', [(0.05, 0.99), (0.01, 2.33)])
def test_bound_matches_fox_2003(k, err, z):
    expected = (k - 1) / (2 * err) * (1 - 2 / (9 * (k - 1)) + np.sqrt(2 / (9 * (k - 1))) * z) ** 3
    assert kld_sample_bound(k, err, z) == pytest.approx(expected, rel=1e-12)


def test_limit_is_clamped_and_rounded_up():
    k = np.array([1, 2, 50, 5000])
    lim = resample_limit(k, 0.05, 0.99, 500, 2000)
    assert list(lim) == [500, 500, max(500, int(np.ceil(kld_sample_bound(50, 0.05, 0.99)))), 2000]
    assert resample_limit(300, 0.05, 0.99, 1, 10 ** 9) == int(np.ceil(kld_sample_bound(300, 0.05, 0.99)))


def test_bins_are_half_metre_and_ten_degrees_with_wrapping_yaw():
    p = np.array([[0.1, 0.1, 0.0], [0.49, 0.49, np.deg2rad(9.9)], [0.51, 0.1, 0.0],
                  [0.1, 0.1, np.pi - 1e-6], [0.1, 0.1, -np.pi + 1e-6], [0.1, 0.1, 3 * np.pi - 1e-6]])
    k = bin_keys(p)
    assert tuple(k[0][:2]) == tuple(k[1][:2]) == (0, 0)
    assert k[2][0] == 1
    assert k[3][2] == 35 and k[4][2] == 0         # +pi and -pi: the last and the first of 36 bins
    assert k[5][2] == k[3][2]                     # 3 pi - eps wraps to pi - eps
    assert occupied_bins(p) == 4


def test_adaptive_count_stops_when_count_exceeds_bound():
    rng = seeded_rng(0)
    # poses spread over many bins: the count is where c > limit(k_c) first holds
    poses = np.column_stack([rng.uniform(0, 3, 5000), rng.uniform(0, 3, 5000), rng.uniform(0, 1, 5000)])
    n = adaptive_count(poses, 0.05, 0.99, 100, 5000)
    k_n = occupied_bins(poses[:n])
    assert n > resample_limit(k_n, 0.05, 0.99, 100, 5000)
    for c in range(1, n):
        assert c <= resample_limit(occupied_bins(poses[:c]), 0.05, 0.99, 100, 5000) or c == n
    # all in one bin: min_particles + 1 (amcl's loop takes one more than the limit)
    tight = np.zeros((3000, 3))
    assert adaptive_count(tight, 0.05, 0.99, 500, 2000) == 501
    # never exceeded: everything
    assert adaptive_count(poses[:50], 0.05, 0.99, 100, 5000) == 50
