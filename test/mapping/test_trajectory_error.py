"""Absolute (aligned) and relative trajectory error on known answers."""
import numpy as np
import pytest

from project4.geometry import compose
from project4.mapping import trajectory_error as te


def _path(n=200):
    t = np.linspace(0, 2 * np.pi, n)
    return np.stack([5 * np.cos(t), 3 * np.sin(t), t + np.pi / 2], axis=1)


def test_rigidly_moved_copy_has_zero_error_after_alignment():
    ref = _path()
    est = compose(np.array([1.0, -2.0, 0.7]), ref)
    xy, th, aligned = te.absolute_error(est, ref)
    assert xy.rmse < 1e-9 and th.max < 1e-9
    assert te.absolute_error(est, ref, align=False)[0].rmse > 1.0
    assert te.relative_error(est, ref, 1.0)[0].max < 1e-9


def test_known_offset_and_relative_scale_error():
    ref = np.stack([np.linspace(0, 20, 201), np.zeros(201), np.zeros(201)], axis=1)   # 0.1 m steps
    est = ref.copy()
    est[:, 0] *= 1.05                                 # 5 % scale error
    rel1, rot1 = te.relative_error(est, ref, 1.0)
    assert rel1.mean == pytest.approx(0.05, abs=1e-9) and rot1.max == 0.0
    assert te.relative_error(est, ref, 10.0)[0].mean == pytest.approx(0.5, abs=1e-9)
    noisy = ref.copy()
    noisy[::2, 1] += 0.1
    noisy[1::2, 1] -= 0.1
    assert te.absolute_error(noisy, ref)[0].rmse == pytest.approx(0.1, abs=0.01)


def test_match_times_and_bad_input():
    i, j = te.match_times([0.0, 1.01, 5.0], [0.0, 0.5, 1.0, 1.5], max_dt=0.05)
    assert i.tolist() == [0, 1] and j.tolist() == [0, 2]
    with pytest.raises(ValueError):
        te.absolute_error(np.zeros((3, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError):
        te.relative_error(_path(), _path(), 0.0)
