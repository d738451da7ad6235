"""Trajectory error of a SLAM estimate against a reference: absolute (after SE(2) alignment) and relative.

Absolute trajectory error (ATE): the estimate is rotated and translated (no scale) onto the reference by
least squares over the positions (Umeyama's method in 2-D), then the position errors are summarized.
Relative error over d-metre segments (as Kuemmerle et al., "On measuring the accuracy of SLAM
algorithms", 2009, and the KITTI odometry metric): for every pose i and the first pose j at least d metres
further along the reference, compare the motion i -> j of the estimate with that of the reference:
e = relative(ref_i -> ref_j, est_i -> est_j); report |e_xy| [m] and |e_theta| [rad]. Needs no alignment.
Both take matching poses (K, 3) (same times); use `match_times` to pair poses by time first.
"""
from typing import NamedTuple

import numpy as np

from project4.geometry import compose, relative, wrap_angle


class ErrorStats(NamedTuple):
    """Summary of errors: rmse, mean, median, max [m or rad]; n samples."""
    rmse: float
    mean: float
    median: float
    max: float
    n: int


def _stats(e):
    e = np.asarray(e, dtype=float)
    if e.size == 0:
        return ErrorStats(np.nan, np.nan, np.nan, np.nan, 0)
    return ErrorStats(float(np.sqrt(np.mean(e ** 2))), float(e.mean()), float(np.median(e)), float(e.max()), e.size)


def _check(est, ref):
    est = np.asarray(est, dtype=float)
    ref = np.asarray(ref, dtype=float)
    if est.shape != ref.shape or est.ndim != 2 or est.shape[1] != 3:
        raise ValueError(f'need two (K, 3) pose arrays of the same shape, got {est.shape} and {ref.shape}')
    if not (np.isfinite(est).all() and np.isfinite(ref).all()):
        raise ValueError('poses must be finite')
    return est, ref


def align_se2(est, ref):
    """The SE(2) transform (3,) that best maps est positions onto ref positions (least squares)."""
    est, ref = _check(est, ref)
    mu_e = est[:, :2].mean(axis=0)
    mu_r = ref[:, :2].mean(axis=0)
    a = est[:, :2] - mu_e
    b = ref[:, :2] - mu_r
    # rotation angle maximizing sum b . R a
    angle = np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    c, s = np.cos(angle), np.sin(angle)
    t = mu_r - np.array([c * mu_e[0] - s * mu_e[1], s * mu_e[0] + c * mu_e[1]])
    return np.array([t[0], t[1], angle])


def absolute_error(est, ref, align=True):
    """(ErrorStats of position error [m], ErrorStats of heading error [rad], aligned est (K, 3))."""
    est, ref = _check(est, ref)
    aligned = compose(align_se2(est, ref), est) if align else est
    e_xy = np.hypot(*(aligned[:, :2] - ref[:, :2]).T)
    e_th = np.abs(wrap_angle(aligned[:, 2] - ref[:, 2]))
    return _stats(e_xy), _stats(e_th), aligned


def relative_error(est, ref, segment):
    """(ErrorStats of translation [m], ErrorStats of rotation [rad]) over segments of `segment` m of reference travel."""
    est, ref = _check(est, ref)
    if not segment > 0:
        raise ValueError(f'segment length must be > 0 m, got {segment!r}')
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(ref[:, :2], axis=0).T))])
    j = np.searchsorted(s, s + segment - 1e-9, side="left")
    i = np.flatnonzero(j < len(s))
    j = j[i]
    e = relative(relative(ref[i], ref[j]), relative(est[i], est[j]))
    return _stats(np.hypot(e[:, 0], e[:, 1])), _stats(np.abs(wrap_angle(e[:, 2])))


def match_times(est_times, ref_times, max_dt=0.05):
    """Pairs (est index (M,), ref index (M,)) of nearest times within max_dt [s]; ref_times sorted."""
    est_times = np.asarray(est_times, dtype=float)
    ref_times = np.asarray(ref_times, dtype=float)
    k = np.clip(np.searchsorted(ref_times, est_times), 1, max(len(ref_times) - 1, 1))
    k = np.where(np.abs(ref_times[k - 1] - est_times) <= np.abs(ref_times[np.minimum(k, len(ref_times) - 1)]
                                                                  - est_times), k - 1, k)
    k = np.minimum(k, len(ref_times) - 1)
    ok = np.abs(ref_times[k] - est_times) <= max_dt
    return np.flatnonzero(ok), k[ok]
