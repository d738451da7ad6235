"""The ground detector on real RGB-D frames with poses: floor planes in the world, their agreement, the
frames' ground laid into one world grid, and how much of the planes' spread the poses explain.

Each frame's prior is the dominant plane of its lower image half (ground_detection.dominant_plane_prior);
the detector is the one the node runs, with REAL_FRAME_VALUES over the defaults (640x480 Kinect frames:
wider normal windows, a height tolerance for carpet and the sensor's noise at 3-4 m).

The poses' share of the spread: each frame is registered onto every other by point-to-plane ICP (Chen &
Medioni, "Object modelling by registration of multiple range images", 1992) over the whole scene (walls,
furniture, floor), starting from the given poses. The ICP correction is the poses' relative error as the
scene's geometry sees it; the floor planes compared after it differ by what the fits themselves (and the
depth sensor's distortion) leave.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

from project4.config_values import config_from_values
from project4.perception.config import GroundDetectionConfig
from project4.perception.floor_plane import Plane, refine_plane
from project4.perception.ground_detection import GroundDetector, dominant_plane_prior
from project4.perception.normals import normal_channels

REAL_FRAME_VALUES = {'normal_radius': 4, 'max_ground_height': 0.04, 'ransac_stride': 8,
                     'ransac_threshold': 0.03, 'ransac_iterations': 100}


def real_frame_config(**overrides) -> GroundDetectionConfig:
    return config_from_values(GroundDetectionConfig, {**REAL_FRAME_VALUES, **overrides})


def detect_frame(frame, config: GroundDetectionConfig, rng: np.random.Generator):
    """GroundResult of one RgbdFrame, seeded from the dominant plane of its lower half (None: no plane)."""
    detector = GroundDetector(config, frame.camera, rng)
    prior = dominant_plane_prior(detector.points(frame.depth), config, rng)
    return None if prior is None else detector.detect(frame.depth, prior)


def world_plane(plane: Plane, pose: np.ndarray) -> Plane:
    """A camera-frame plane in the world of a camera-to-world pose (4x4)."""
    normal = pose[:3, :3] @ plane.normal
    return Plane(normal, float(plane.offset - normal @ pose[:3, 3]))


def to_world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    return points @ pose[:3, :3].T + pose[:3, 3]


class PairAgreement(NamedTuple):
    """Between two frames' world floor planes: normal angle [deg]; offset difference [m] at the world origin;
    offset where the floor was seen [m]: the mean of |median height of one frame's ground points above the
    other's plane| both ways."""
    i: int
    j: int
    angle_deg: float
    offset_origin: float
    offset_floor: float


def pair_agreements(planes, ground_points) -> list[PairAgreement]:
    """All pairs of world planes [Plane] with their frames' world ground points [(N, 3)]."""
    out = []
    for i in range(len(planes)):
        for j in range(i + 1, len(planes)):
            hij = np.median(planes[j].heights(ground_points[i]))
            hji = np.median(planes[i].heights(ground_points[j]))
            out.append(PairAgreement(i, j, float(np.degrees(planes[i].angle_to(planes[j]))),
                                     abs(planes[i].offset - planes[j].offset), 0.5 * (abs(hij) + abs(hji))))
    return out


def half_fit_spread(result, rng: np.random.Generator, irls_iterations: int = 4):
    """(angle [deg], offset [m]) between least-squares planes fitted to the left and the right half of one
    frame's ground pixels (camera frame, offsets compared at the ground points' centroid): what one fit's
    own data and the sensor's distortion leave undetermined, without any pose."""
    cols = np.nonzero(result.mask)[1]
    points = result.points[result.mask]
    split = np.median(cols)
    halves = [points[cols < split], points[cols >= split]]
    fits = [refine_plane(h, result.plane, 0.06, irls_iterations) for h in halves]
    centroid = points.mean(axis=0)
    return (float(np.degrees(fits[0].angle_to(fits[1]))),
            float(abs(fits[0].heights(centroid) - fits[1].heights(centroid))))


def _skew_solve(src, dst, normals):
    """Small-motion point-to-plane step: (rotation vector (3,), translation (3,)) minimizing
    sum ((R src + t - dst) . n)^2 linearized at R = I."""
    a = np.hstack([np.cross(src, normals), normals])
    b = np.einsum('ij,ij->i', dst - src, normals)
    x, *_ = np.linalg.lstsq(a, b, rcond=None)
    return x[:3], x[3:]


def _rotation(w):
    angle = np.linalg.norm(w)
    if angle < 1e-12:
        return np.eye(3)
    k = w / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def frame_cloud(frame, exclude=None, radius: int = 4, stride: int = 4):
    """(points (N, 3), normals (N, 3)) of a frame in its camera frame, every `stride`-th pixel, without the
    pixels of `exclude` ((H, W) bool, e.g. the ground: the registration then owes nothing to the floor)."""
    depth = frame.depth if exclude is None else np.where(exclude, np.nan, frame.depth)
    pts = frame.camera.backproject(depth).astype(np.float32)
    nx, ny, nz = normal_channels(pts[..., 0], pts[..., 1], pts[..., 2], radius)
    normals = np.stack([nx, ny, nz], axis=-1)[::stride, ::stride].reshape(-1, 3)
    pts = pts[::stride, ::stride].reshape(-1, 3)
    ok = np.isfinite(normals).all(axis=1) & np.isfinite(pts).all(axis=1)
    return pts[ok].astype(float), normals[ok].astype(float)


def icp_correction(source, target, source_pose, target_pose, iterations: int = 30,
                   max_distances=(0.2, 0.1, 0.05)):
    """4x4 world correction C (the source frame's pose becomes C @ source_pose) aligning the source cloud
    (points, normals) onto the target cloud by point-to-plane ICP; pairs farther apart than the current
    `max_distances` entry (stepped down over the iterations) are left out. Returns (C, rms residual [m],
    pairs used)."""
    tgt = to_world(target[0], target_pose)
    tgt_n = target[1] @ target_pose[:3, :3].T
    tree = cKDTree(tgt)
    src0 = to_world(source[0], source_pose)
    c = np.eye(4)
    rms, used = np.nan, 0
    for k in range(iterations):
        limit = max_distances[min(k * len(max_distances) // iterations, len(max_distances) - 1)]
        src = src0 @ c[:3, :3].T + c[:3, 3]
        dist, idx = tree.query(src, distance_upper_bound=limit)
        ok = np.isfinite(dist)
        used = int(np.count_nonzero(ok))
        if used < 100:
            break
        w, t = _skew_solve(src[ok], tgt[idx[ok]], tgt_n[idx[ok]])
        step = np.eye(4)
        step[:3, :3] = _rotation(w)
        step[:3, 3] = t
        c = step @ c
        res = np.einsum('ij,ij->i', src[ok] - tgt[idx[ok]], tgt_n[idx[ok]])
        rms = float(np.sqrt(np.mean(res ** 2)))
    return c, rms, used


def rotation_angle_deg(t: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(t[:3, :3]) - 1.0) / 2.0, -1.0, 1.0))))


class GridAgreement(NamedTuple):
    """Ground pixels of all frames laid into one grid of `cell` [m] on the mean world floor plane: cells seen
    by two or more frames (`overlap_cells`), the median over frame pairs and shared cells of the per-channel
    mean absolute colour difference (of 255) and of the height difference [m]; `brightness_correlation`:
    the correlation of the shared cells' brightness between the frames (the carpet's shading and pattern
    landing on the same cells); `*_shifted`: the same with frame k's grid shifted by k * `shift` [m] along
    the plane (what unrelated cells give)."""
    cell: float
    overlap_cells: int
    colour_difference: float
    height_difference: float
    brightness_correlation: float
    colour_shifted: float
    brightness_correlation_shifted: float


def _cell_means(keys, values):
    uniq, inv = np.unique(keys, return_inverse=True)
    sums = np.zeros((len(uniq), values.shape[1]))
    np.add.at(sums, inv, values)
    counts = np.bincount(inv, minlength=len(uniq))
    return dict(zip(uniq.tolist(), sums / counts[:, None]))


def grid_agreement(planes, ground_points, ground_colours, cell: float = 0.05, shift: float = 0.5):
    """GridAgreement of frames' world ground points [(N, 3)] with their colours [(N, 3) uint8]."""
    normal = np.mean([p.normal for p in planes], axis=0)
    normal /= np.linalg.norm(normal)
    offset = float(np.mean([p.offset for p in planes]))
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)

    def grids(dx):
        out = []
        for k, (p, c) in enumerate(zip(ground_points, ground_colours)):
            moved = k * dx
            iu = np.floor((p @ u + moved) / cell).astype(np.int64)
            iv = np.floor((p @ v) / cell).astype(np.int64)
            keys = iu * 1_000_003 + iv
            values = np.column_stack([c.astype(float), p @ normal + offset])
            out.append(_cell_means(keys, values))
        return out

    def compare(gs):
        colour, height, corr, seen = [], [], [], set()
        for i in range(len(gs)):
            for j in range(i + 1, len(gs)):
                shared = gs[i].keys() & gs[j].keys()
                seen |= shared
                if not shared:
                    continue
                a = np.array([gs[i][k] for k in shared])
                b = np.array([gs[j][k] for k in shared])
                colour.append(np.abs(a[:, :3] - b[:, :3]).mean(axis=1))
                height.append(np.abs(a[:, 3] - b[:, 3]))
                if len(shared) > 10:
                    corr.append(np.corrcoef(a[:, :3].mean(axis=1), b[:, :3].mean(axis=1))[0, 1])
        if not colour:
            return 0, np.nan, np.nan, np.nan
        return (len(seen), float(np.median(np.concatenate(colour))), float(np.median(np.concatenate(height))),
                float(np.median(corr)) if corr else np.nan)

    n, colour, height, corr = compare(grids(0.0))
    _, colour_shifted, _, corr_shifted = compare(grids(shift))
    return GridAgreement(cell, n, colour, height, corr, colour_shifted, corr_shifted)
