"""Point-to-line ICP (Censi, "An ICP variant using a point-to-line metric", ICRA 2008), vectorized.

`match(reference, points, guess, config)` finds the pose q = (x, y, theta) of the current scan's frame in
the reference (keyframe) scan's frame minimising sum_i w_i (n_i . (R(theta) p_i + t - q_i))^2, with
q_i, n_i the nearest reference point and its line normal. Each iteration is one Gauss-Newton step on
the linearised residuals (exact in x, y; first order in theta) with iteratively re-weighted robust
weights:

- pairs farther apart than max_correspondence_dist are not used;
- the residual scale s is the `outliers_adaptive_order` quantile of |r| divided by the same quantile of a
  unit Gaussian (so s estimates the residual sigma), floored at sigma / 2;
- w_i = line_quality_i / (1 + (r_i / (outliers_adaptive_mult * s))^2) (Cauchy): large residuals lose
  weight smoothly but are never cut by rank, so the few correspondences that fix the motion along a
  corridor (box faces, end walls) keep pulling.

Degeneracy: the geometric information matrix J^T Q J (Q: line qualities, not the residual weights, so
that a wrong guess cannot hide the few correspondences able to correct it; theta scaled by
`degeneracy_length` so its units match x, y) is eigen-decomposed each step; along an eigen-direction
whose eigenvalue (in effective correspondences) is below `degeneracy_min_eigenvalue` the step is zero,
so that component stays at the guess (the prediction), as in "solution remapping" (Zhang, Kaess and
Singh, ICRA 2016). The step is the Gauss-Newton step of J^T W J restricted to the other directions.

Covariance: s_r^2 (J^T W J)^-1 on the constrained directions, s_r^2 the weighted residual variance; the
degenerate directions get the guess's variance (scaled units): the match says nothing there.
"""
import functools
import math
from typing import NamedTuple

import numpy as np
from scipy.special import erfinv

from project4.geometry import wrap_angle
from project4.scan_matching.correspondences import find_correspondences


class MatchResult(NamedTuple):
    """Outcome of one PL-ICP match.

    pose: (3,) current scan frame in the reference frame (x [m], y [m], theta [rad]).
    covariance: (3, 3) of pose [m^2, m rad, rad^2].
    information: (3,) eigenvalues of the scaled geometric information matrix [effective correspondences].
    degenerate: number of eigen-directions that kept the guess (0..3).
    correspondences: number of pairs with weight above one half.
    residual: weighted RMS point-to-line residual [m].
    iterations: Gauss-Newton steps taken.
    converged: the last step was below epsilon_xy and epsilon_theta.
    ok: the match is usable (enough correspondences, residual below max_residual, finite).
    reason: '' when ok, else why not.
    """
    pose: np.ndarray
    covariance: np.ndarray
    information: np.ndarray
    degenerate: int
    correspondences: int
    residual: float
    iterations: int
    converged: bool
    ok: bool
    reason: str


def _failed(guess, reason, iterations=0, correspondences=0, residual=np.inf):
    return MatchResult(np.asarray(guess, dtype=float).copy(), np.diag([1.0, 1.0, 1.0]), np.zeros(3), 3,
                       correspondences, residual, iterations, False, False, reason)


@functools.lru_cache(maxsize=16)
def gaussian_abs_quantile(order):
    """q such that P(|z| <= q) = order for a unit Gaussian z."""
    return float(np.sqrt(2.0) * erfinv(order))


def match(reference, points, guess, config, guess_std=None):
    """PL-ICP of `points` (N, 2) [m] (current scan frame) against `reference` (a correspondences.Reference).

    guess: (3,) initial pose of the current frame in the reference frame (the prediction).
    config: LaserScanMatcherConfig (max_iterations, max_correspondence_dist, epsilon_xy, epsilon_theta,
    sigma, outliers_adaptive_order, outliers_adaptive_mult, use_point_to_line_distance,
    min_correspondences, max_residual, degeneracy_min_eigenvalue, degeneracy_length,
    max_linear_correction). guess_std [m]: uncertainty of the guess, the std given to degenerate
    directions in the covariance (default max_linear_correction). Returns a MatchResult (never raises on
    bad geometry: ok=False instead).
    """
    x = np.asarray(guess, dtype=float).copy()
    points = np.asarray(points, dtype=float)
    if reference.tree is None or len(points) < config.min_correspondences:
        return _failed(x, 'too few valid readings')
    z_order = gaussian_abs_quantile(config.outliers_adaptive_order)
    scale_len = config.degeneracy_length
    d = np.array([1.0, 1.0, 1.0 / scale_len])
    point_to_line = bool(config.use_point_to_line_distance)
    converged = False
    stats = None
    it = 0
    if point_to_line:   # one gather per iteration: rows point x, y, normal x, y, line quality of the reference
        packed = reference.packed
        if packed is None:
            packed = np.concatenate([reference.points.T, reference.normals.T, reference.weights[None]])
    points_t = np.ascontiguousarray(points.T)              # (2, N)
    min_eig = max(config.degeneracy_min_eigenvalue, 1e-9)
    for it in range(1, config.max_iterations + 1):
        c, s = math.cos(x[2]), math.sin(x[2])
        moved = np.array([[c, -s], [s, c]]) @ points_t      # R(theta) p + t, (2, N)
        moved[0] += x[0]
        moved[1] += x[1]
        qi, rj = find_correspondences(reference, moved.T, config.max_correspondence_dist, bool(config.use_corr_tricks))
        if len(qi) < config.min_correspondences:
            return _failed(x, f'too few correspondences ({len(qi)})', it, len(qi))
        mp = moved.take(qi, axis=1)                         # (2, K) the paired readings, moved
        if point_to_line:
            ref = packed.take(rj, axis=1)                   # (5, K)
            normal, quality = ref[2:4], ref[4]
            # r = n . (p - q) with p = R p_i + t; jac rows d r / d (tx, ty, theta) = (nx, ny, n . perp(R p_i))
            # (perp(v) = (-vy, vx)); the residual is the jac's fourth row, so one product gives J^T W J, J^T W r
            jr = np.empty((4, len(qi)))
            jr[:2] = normal
            np.subtract(mp, ref[:2], out=ref[:2])
            np.einsum('ij,ij->j', normal, ref[:2], out=jr[3])
            mp[0] -= x[0]
            mp[1] -= x[1]
            np.subtract(normal[1] * mp[0], normal[0] * mp[1], out=jr[2])
        else:  # point-to-point: the two axis residuals of each pair
            q = reference.points[rj].T
            k = len(qi)
            quality = np.repeat(reference.weights[rj], 2)
            jr = np.zeros((4, 2 * k))
            jr[0, 0::2] = 1.0
            jr[1, 1::2] = 1.0
            jr[3, 0::2], jr[3, 1::2] = mp[0] - q[0], mp[1] - q[1]
            mp[0] -= x[0]
            mp[1] -= x[1]
            jr[2, 0::2], jr[2, 1::2] = -mp[1], mp[0]
        jr[2] *= d[2]
        r = jr[3]
        a = np.abs(r)
        kth = min(int(config.outliers_adaptive_order * len(a)), len(a) - 1)
        scale = max(np.partition(a, kth)[kth] / z_order, 0.5 * config.sigma)
        np.multiply(a, 1.0 / (config.outliers_adaptive_mult * scale), out=a)
        a *= a
        a += 1.0
        w = np.divide(quality, a, out=a)
        # [J^T W J, J^T W r] and the geometric J^T Q J in one product
        moments = np.stack([jr * w, jr * quality]) @ jr[:3].T          # (2, 4, 3)
        hess, grad = moments[0, :3], moments[0, 3]
        # degeneracy from the geometry alone (line quality, not residual weights: a wrong guess must not
        # hide the few correspondences that can correct it)
        eigval, eigvec = np.linalg.eigh(moments[1, :3])
        good = eigval >= min_eig
        if good.all():           # the step in the whole space: the reduced problem is J^T W J itself
            basis = None
            reduced = hess
        else:
            basis = eigvec[:, good]                          # the step lives in the constrained subspace
            if basis.shape[1] == 0:
                return _failed(guess, 'no constrained direction', it, len(qi))
            reduced = basis.T @ hess @ basis
        # reduced is symmetric positive semi-definite: its 2-norm condition number is the eigenvalue ratio
        red_val, red_vec = np.linalg.eigh(reduced)
        if not red_val[0] > red_val[-1] * 1e-12:
            return _failed(guess, 'no constrained direction', it, len(qi))
        step = red_vec @ ((red_vec.T @ (grad if basis is None else basis.T @ grad)) / red_val)
        step = -(step if basis is None else basis @ step) * d
        stats = (w, r, eigval, eigvec, good, basis, red_val, red_vec)
        if not np.all(np.isfinite(step)):
            return _failed(guess, 'diverged', it, len(qi))
        x = x + step
        x[2] = wrap_angle(x[2])
        if math.hypot(step[0], step[1]) < config.epsilon_xy and abs(step[2]) < config.epsilon_theta:
            converged = True
            break
    w, r, eigval, eigvec, good, basis, red_val, red_vec = stats
    wsum = w.sum()
    wrr = float(w @ (r * r))
    res_var = wrr / max(wsum - 3.0, 1.0)
    residual = math.sqrt(wrr / max(wsum, 1e-12))
    ncorr = int(np.count_nonzero(w > 0.5))
    inv_reduced = (red_vec / red_val) @ red_vec.T
    cov = res_var * (inv_reduced if basis is None else basis @ inv_reduced @ basis.T)
    loose = eigvec[:, ~good]
    loose_std = config.max_linear_correction if guess_std is None else float(guess_std)
    cov = cov + loose_std ** 2 * (loose @ loose.T)
    cov = cov * np.outer(d, d)
    ok, reason = True, ''
    if ncorr < config.min_correspondences:
        ok, reason = False, f'too few correspondences ({ncorr})'
    elif residual > config.max_residual:
        ok, reason = False, f'residual {residual:.3f} m above max_residual {config.max_residual} m'
    return MatchResult(x, cov, eigval, int(np.count_nonzero(~good)), ncorr, residual, it, converged, ok, reason)
