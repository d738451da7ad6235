"""The floor plane: its prior from the camera mount, and a robust fit seeded from that prior.

A plane is (n, d) in the camera's optical frame: n a unit normal pointing from the floor up towards the
camera, so that n . p + d is the height of point p above the floor and d is the camera's height. The fit
is RANSAC (Fischler & Bolles, "Random sample consensus", CACM 24(6), 1981) over points near the prior
plane, with hypotheses that leave the prior by more than a gate refused, then iteratively reweighted least
squares (Tukey's biweight with a MAD scale; Holland & Welsch, "Robust regression using iteratively
reweighted least-squares", 1977) of the best hypothesis' neighbourhood: each step the weighted centroid and
the smallest eigenvector of the weighted scatter (total least squares).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .pinhole import LINK_FROM_OPTICAL, camera_link_to_base


class Plane(NamedTuple):
    """n . p + d = height above the plane, in the optical frame; n (3,) unit, pointing to the camera side."""
    normal: np.ndarray
    offset: float

    def heights(self, points: np.ndarray) -> np.ndarray:
        """(...) signed height [m] of points (..., 3) above the plane."""
        return points @ self.normal + self.offset

    def angle_to(self, other: "Plane") -> float:
        """[rad] angle between the two planes' normals."""
        return float(np.arccos(np.clip(np.dot(self.normal, other.normal), -1.0, 1.0)))

    def coefficients(self) -> np.ndarray:
        """(4,) a, b, c, d with a x + b y + c z + d = 0."""
        return np.append(self.normal, self.offset)


def plane_from_mount(base_from_optical: np.ndarray, floor_z: float = 0.0) -> Plane:
    """The floor z = floor_z of base_link as a Plane in the optical frame of a camera at 4x4
    `base_from_optical` (base_link <- optical)."""
    rotation, translation = base_from_optical[:3, :3], base_from_optical[:3, 3]
    up = np.array([0.0, 0.0, 1.0])
    return Plane(rotation.T @ up, float(translation[2] - floor_z))


def optical_to_base(x: float, y: float, height: float, pitch: float, roll: float = 0.0,
                    yaw: float = 0.0) -> np.ndarray:
    """4x4 base_link <- optical frame of a camera_link at (x, y, height) with yaw, pitch (down), roll [rad]."""
    t = camera_link_to_base(x, y, height, pitch, yaw, roll)
    t[:3, :3] = t[:3, :3] @ LINK_FROM_OPTICAL
    return t


def plane_from_height_pitch(height: float, pitch: float, roll: float = 0.0) -> Plane:
    """The floor seen from a camera `height` [m] above it, pitched down `pitch` and rolled `roll` [rad]."""
    return plane_from_mount(optical_to_base(0.0, 0.0, height, pitch, roll))


def height_pitch_roll(plane: Plane):
    """(height [m], pitch [rad, positive down], roll [rad]) of the camera that sees `plane` as the floor:
    the inverse of plane_from_height_pitch."""
    nx, ny, nz = plane.normal
    pitch = float(np.arcsin(np.clip(-nz, -1.0, 1.0)))
    roll = float(np.arctan2(-nx, -ny))
    return float(plane.offset), pitch, roll


class FloorPrior(NamedTuple):
    """Where the floor is expected (a Plane) and how far a fit may leave it: `max_angle` [rad] between the
    normals, `max_offset` [m] between the offsets (camera heights)."""
    plane: Plane
    max_angle: float
    max_offset: float

    def admits(self, normals: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        """(K,) whether planes (K, 3), (K,) lie inside the gate."""
        cos = normals @ self.plane.normal
        return (cos >= np.cos(self.max_angle)) & (np.abs(offsets - self.plane.offset) <= self.max_offset)


class PlaneFit(NamedTuple):
    """A fitted plane, the number of points it was fitted to and of RANSAC's best consensus, and `status`:
    '' (fitted), 'few_points' or 'gate' (the prior's plane is returned then)."""
    plane: Plane
    n_points: int
    n_consensus: int
    status: str


def fit_plane_lsq(points: np.ndarray, weights: np.ndarray | None = None):
    """(normal (3,), offset) of the (weighted) total-least-squares plane through (N, 3) points: the
    weighted centroid and the scatter's smallest eigenvector. The normal's sign is arbitrary."""
    w = np.ones(len(points)) if weights is None else weights
    centroid = (w @ points) / w.sum()
    q = points - centroid
    scatter = (q * w[:, None]).T @ q
    _, vectors = np.linalg.eigh(scatter)
    normal = vectors[:, 0]
    return normal, float(-normal @ centroid)


def _orient(normals, offsets, towards):
    sign = np.where(normals @ towards < 0.0, -1.0, 1.0)
    return normals * sign[:, None], offsets * sign


def ransac_plane(points: np.ndarray, prior: FloorPrior, iterations: int, threshold: float,
                 rng: np.random.Generator):
    """(Plane or None, consensus count) of the best of `iterations` three-point hypotheses from (N, 3)
    points that the prior's gate admits; consensus = points within `threshold` [m]. All at once, vectorized."""
    n = len(points)
    if n < 3:
        return None, 0
    idx = rng.integers(0, n, size=(iterations, 3))
    a, b, c = points[idx[:, 0]], points[idx[:, 1]], points[idx[:, 2]]
    normals = np.cross(b - a, c - a)
    norm = np.linalg.norm(normals, axis=1)
    good = norm > 1e-9
    normals = normals[good] / norm[good, None]
    offsets = -np.einsum('ij,ij->i', normals, a[good])
    normals, offsets = _orient(normals, offsets, prior.plane.normal)
    keep = prior.admits(normals, offsets)
    normals, offsets = normals[keep], offsets[keep]
    if len(normals) == 0:
        return None, 0
    consensus = (np.abs(points @ normals.T + offsets) <= threshold).sum(axis=0)
    best = int(np.argmax(consensus))
    return Plane(normals[best], float(offsets[best])), int(consensus[best])


TUKEY_C = 4.685     # Tukey biweight tuning constant (95 % efficiency under Gaussian residuals)
MAD_TO_SIGMA = 1.4826


def refine_plane(points: np.ndarray, plane: Plane, max_scale: float, iterations: int,
                 min_scale: float = 1e-3) -> Plane:
    """IRLS with Tukey's biweight, starting from `plane`: each step the residuals' scale is
    TUKEY_C * 1.4826 * their median absolute deviation (clipped to [min_scale, max_scale] [m]); residuals
    beyond it get no weight. Keeps the normal on the side of the start's."""
    for _ in range(iterations):
        res = points @ plane.normal + plane.offset
        near = np.abs(res) < max_scale
        if np.count_nonzero(near) < 3:
            break
        scale = np.clip(TUKEY_C * MAD_TO_SIGMA * np.median(np.abs(res[near])), min_scale, max_scale)
        r = res / scale
        w = np.where(np.abs(r) < 1.0, (1.0 - r * r) ** 2, 0.0)
        if np.count_nonzero(w) < 3:
            break
        normal, offset = fit_plane_lsq(points, w)
        if normal @ plane.normal < 0.0:
            normal, offset = -normal, -offset
        plane = Plane(normal, offset)
    return plane


def fit_floor(points: np.ndarray, prior: FloorPrior, rng: np.random.Generator, iterations: int = 64,
              threshold: float = 0.02, irls_iterations: int = 4, min_points: int = 50,
              normals: np.ndarray | None = None, max_normal_angle: float = np.pi / 2) -> PlaneFit:
    """Robust floor fit to candidate points (N, 3) [m, optical frame]: RANSAC within the prior's gate, then
    IRLS (refine_plane, scale at most 2 * threshold) over the points whose `normals` (N, 3), when given, are
    within `max_normal_angle` [rad] of the RANSAC plane's. If there are fewer than `min_points` points or
    consensus, or the refined plane leaves the gate, the prior's plane is returned with the reason in
    `status`."""
    points = np.asarray(points, dtype=float)
    finite = np.isfinite(points).all(axis=1)
    points = points[finite]
    if len(points) < min_points:
        return PlaneFit(prior.plane, len(points), 0, 'few_points')
    plane, consensus = ransac_plane(points, prior, iterations, threshold, rng)
    if plane is None or consensus < min_points:
        return PlaneFit(prior.plane, len(points), consensus, 'few_points')
    if normals is not None:
        with np.errstate(invalid='ignore'):
            flat = np.asarray(normals, dtype=float)[finite] @ plane.normal >= np.cos(max_normal_angle)
        if np.count_nonzero(flat) >= min_points:
            points = points[flat]
    plane = refine_plane(points, plane, 2.0 * threshold, irls_iterations)
    if not prior.admits(plane.normal[None], np.array([plane.offset]))[0]:
        return PlaneFit(prior.plane, len(points), consensus, 'gate')
    return PlaneFit(plane, len(points), consensus, '')
