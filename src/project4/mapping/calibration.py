"""Odometry calibration from a run with a reference trajectory: distance scale(s) and effective separation.

The encoders report wheel travel with the nominal wheel radius, ds_l and ds_r [m]; the true travel is
s_l * ds_l and s_r * ds_r. Over a segment k of the run (about `segment_length` metres of reference travel)
with summed wheel travel L_k, R_k, reference signed distance D_k and reference heading change T_k:

    D_k = (s_l L_k + s_r R_k) / 2,        T_k = (s_r R_k - s_l L_k) / (c B)

Only the product c B (the effective separation) shows in the heading: with a nominal B, c = (c B) / B.

- `calibrate(..., per_wheel=False)`: one scale s (least squares of D_k = s (L_k + R_k) / 2, i.e. from the
  reference path length), then c B from the heading changes (least squares of T_k = s (R_k - L_k) / (c B)).
- `per_wheel=True`: s_l, s_r and c B at once from the linear system
  [L_k / 2, R_k / 2, 0] x = D_k and [-L_k, R_k, -T_k] x = 0 with x = (s_l, s_r, c B).
"""
from typing import NamedTuple

import numpy as np

from project4.geometry import wrap_angle


class CalibrationError(ValueError):
    """The run cannot determine the parameters (too short, no turning, mismatched arrays)."""


class SegmentIncrements(NamedTuple):
    """Per-segment sums (K,): left and right wheel travel [m], reference signed distance [m] and heading
    change [rad]."""
    left: np.ndarray
    right: np.ndarray
    distance: np.ndarray
    turn: np.ndarray


class CalibrationResult(NamedTuple):
    """distance_scale (mean of the two wheels' scales), left_scale, right_scale [1]; effective_separation
    c B [m]; slip_factor c for the nominal B; wheel_radius [m] = nominal radius x distance_scale;
    ticks_per_metre (NaN without ticks_per_rev); rms residuals of the segment distances [m] and turns
    [rad]; n_segments."""
    distance_scale: float
    left_scale: float
    right_scale: float
    effective_separation: float
    slip_factor: float
    wheel_radius: float
    ticks_per_metre: float
    rms_distance: float
    rms_turn: float
    n_segments: int


def segment_increments(ds_left, ds_right, ref_poses, segment_length=1.0, knot_spacing=0.1):
    """Sum the wheel travel (N,) [m] and the reference poses (N + 1, 3) (at the same times: step k runs
    from ref_poses[k] to ref_poses[k + 1]) over consecutive segments of about `segment_length` [m].

    The reference distance is measured along knots every `knot_spacing` [m] of wheel travel (chords
    signed by the heading: backwards counts negative), so that the reference's own noise does not
    lengthen the path as it would over its every sample. A last segment shorter than half is merged."""
    ds_left = np.asarray(ds_left, dtype=float).ravel()
    ds_right = np.asarray(ds_right, dtype=float).ravel()
    ref = np.asarray(ref_poses, dtype=float)
    if ds_left.shape != ds_right.shape or ref.shape != (ds_left.size + 1, 3):
        raise CalibrationError(f'wheel travel {ds_left.shape}, {ds_right.shape} and reference poses '
                               f'{ref.shape} do not match (expected (N,), (N,), (N + 1, 3))')
    if not (segment_length > 0 and 0 < knot_spacing <= segment_length):
        raise CalibrationError(f'need 0 < knot_spacing ({knot_spacing!r}) <= segment_length ({segment_length!r})')
    zero = np.zeros(1)
    cum_l = np.concatenate([zero, np.cumsum(ds_left)])
    cum_r = np.concatenate([zero, np.cumsum(ds_right)])
    travel = np.concatenate([zero, np.cumsum(0.5 * np.abs(ds_left + ds_right))])
    theta = ref[0, 2] + np.concatenate([zero, np.cumsum(wrap_angle(np.diff(ref[:, 2])))])   # unwrapped
    knots = np.unique(np.concatenate([np.searchsorted(travel, np.arange(0.0, travel[-1], knot_spacing) - 1e-9),
                                      [ds_left.size]]))
    step = np.diff(ref[knots, :2], axis=0)
    heading = 0.5 * (theta[knots[:-1]] + theta[knots[1:]])
    along = step[:, 0] * np.cos(heading) + step[:, 1] * np.sin(heading)
    chord = np.hypot(step[:, 0], step[:, 1]) * np.where(along < 0, -1.0, 1.0)
    # segment boundaries: every segment_length of knot travel; a short last one joins the one before
    knot_travel = travel[knots]
    bounds = np.unique(np.concatenate([np.searchsorted(knot_travel, np.arange(0.0, knot_travel[-1],
                                                                              segment_length) - 1e-9),
                                       [knots.size - 1]]))
    if bounds.size > 2 and knot_travel[bounds[-1]] - knot_travel[bounds[-2]] < 0.5 * segment_length:
        bounds = np.delete(bounds, -2)
    chord_cum = np.concatenate([zero, np.cumsum(chord)])
    idx = knots[bounds]
    return SegmentIncrements(np.diff(cum_l[idx]), np.diff(cum_r[idx]), np.diff(chord_cum[bounds]),
                             np.diff(theta[idx]))


def calibrate(ds_left, ds_right, ref_poses, nominal_separation, nominal_radius=1.0, ticks_per_rev=None,
              segment_length=1.0, per_wheel=False, knot_spacing=0.1):
    """Estimate the odometry parameters (see the module docstring) -> CalibrationResult.

    ds_left, ds_right (N,) [m]: wheel travel computed with the nominal radius; ref_poses (N + 1, 3) the
    reference (x, y, theta) at the encoder times."""
    seg = segment_increments(ds_left, ds_right, ref_poses, segment_length, knot_spacing)
    if seg.left.size < 3:
        raise CalibrationError(f'only {seg.left.size} segments of {segment_length} m: the run is too short')
    odo_dist = 0.5 * (seg.left + seg.right)
    diff = seg.right - seg.left
    if np.sum(seg.turn ** 2) < 1e-4 or np.sum(diff ** 2) < 1e-12:
        raise CalibrationError('the run does not turn: the separation cannot be estimated')
    if per_wheel:
        a = np.concatenate([np.stack([0.5 * seg.left, 0.5 * seg.right, np.zeros_like(seg.left)], axis=1),
                            np.stack([-seg.left, seg.right, -seg.turn], axis=1)])
        b = np.concatenate([seg.distance, np.zeros_like(seg.turn)])
        (s_l, s_r, sep), *_ = np.linalg.lstsq(a, b, rcond=None)
    else:
        s = float(np.dot(seg.distance, odo_dist) / np.dot(odo_dist, odo_dist))
        k = float(np.dot(seg.turn, s * diff) / np.dot(s * diff, s * diff))     # T = k s (R - L), k = 1/(cB)
        s_l = s_r = s
        sep = 1.0 / k
    s_l, s_r, sep = float(s_l), float(s_r), float(sep)
    if not (sep > 0 and s_l > 0 and s_r > 0):
        raise CalibrationError(f'no physical solution (scales {s_l:.3g}, {s_r:.3g}, separation {sep:.3g})')
    res_d = seg.distance - 0.5 * (s_l * seg.left + s_r * seg.right)
    res_t = seg.turn - (s_r * seg.right - s_l * seg.left) / sep
    scale = 0.5 * (s_l + s_r)
    radius = nominal_radius * scale
    tpm = ticks_per_rev / (2.0 * np.pi * radius) if ticks_per_rev else float('nan')
    return CalibrationResult(scale, s_l, s_r, sep, sep / nominal_separation, radius, float(tpm),
                             float(np.sqrt(np.mean(res_d ** 2))), float(np.sqrt(np.mean(res_t ** 2))),
                             int(seg.left.size))
