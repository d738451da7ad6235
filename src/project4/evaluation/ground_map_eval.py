"""The ground map measured on one lap of the course track, offline (no ROS): coverage, colour, lane lines.

The car follows the course centre line (project4.mapping.simulated_lap.true_lap_poses) at `speed`; the
simulator's depth camera (project4.sim.depth_camera) renders a frame at its rate at each true pose; the
frame's ground pixels (the simulator's floor labels, or the ground detector's mask) are laid into a
GroundMap at the pose the localization would give: the true one, or the true one perturbed by a smooth
random error standing for AMCL (`amcl_pose_errors`: per-axis AR(1) processes whose stationary std give
AMCL's position and yaw RMSE in the full stack, AMCL_POSITION_RMSE and AMCL_YAW_RMSE). Then:

- coverage: the share of floor (free) cells within `coverage_radius` of the driven line that are seen;
- colour error: the mean absolute difference per channel (of 255) between the ground map and the floor
  texture over the seen floor cells;
- lane lines: cells whose colour is nearer the lane paint than the tiles' brightest tone count as lane in the
  ground map; `lane_precision`: the share of them within one cell (8-neighbourhood) of a painted cell,
  `lane_recall`: the share of the seen painted cells within one cell of a lane cell of the map.
"""
import math
from typing import NamedTuple

import cv2
import numpy as np

from project4.mapping.ground_map import GroundMap, GroundMapConfig
from project4.mapping.simulated_lap import true_lap_poses
from project4.maps.floor_texture import LANE_COLOUR, TILE_COLOURS, lane_mask
from project4.sim.depth_camera import LABEL_FLOOR, DepthCamera, DepthCameraConfig
from project4.sim.lidar import RayCaster

# AMCL's error in the full stack (make evaluate; its targets: 0.03 m, 1 deg), as its worst runs give it
AMCL_POSITION_RMSE = 0.023  # [m] 2-D
AMCL_YAW_RMSE = math.radians(0.34)  # [rad]
AMCL_CORRELATION_TIME = 1.0  # [s] of the error processes (AMCL's estimate wanders slowly)


class GroundMapResult(NamedTuple):
    """Figures of one evaluation (see the module doc) and the maps they come from."""
    coverage: float
    colour_error: float               # mean over channels
    colour_error_rgb: tuple           # per channel
    lane_precision: float
    lane_recall: float
    frames: int
    region_cells: int
    seen_cells: int
    pose_error_rmse: float            # [m] of the poses laid with
    yaw_error_rmse: float             # [rad]
    ground: GroundMap
    region: np.ndarray                # (H, W) bool: the floor cells of the coverage figure


def amcl_pose_errors(n, rate, rng, position_rmse=AMCL_POSITION_RMSE, yaw_rmse=AMCL_YAW_RMSE,
                     correlation_time=AMCL_CORRELATION_TIME):
    """(n, 3) pose errors (dx, dy [m], dyaw [rad]) sampled at `rate` [Hz]: independent stationary AR(1)
    processes, x and y each of std position_rmse / sqrt(2), yaw of std yaw_rmse, correlation time
    `correlation_time` [s]."""
    a = math.exp(-1.0 / (rate * correlation_time))
    std = np.array([position_rmse / math.sqrt(2.0), position_rmse / math.sqrt(2.0), yaw_rmse])
    drive = rng.standard_normal((n, 3)) * std * math.sqrt(1.0 - a * a)
    out = np.empty((n, 3))
    out[0] = rng.standard_normal(3) * std
    for k in range(1, n):  # a recursion in time (n ~ 400 frames)
        out[k] = a * out[k - 1] + drive[k]
    return out


def driven_region(occupancy_map, path_xy, radius):
    """(H, W) bool: free cells whose centre lies within `radius` [m] of the polyline `path_xy` (N, 2)."""
    line = np.ones(occupancy_map.data.shape, np.uint8)
    u, v = occupancy_map.world_to_map(path_xy[:, 0], path_xy[:, 1])
    pts = np.stack([u, v], axis=1)  # cell units: x = column, y = row
    cv2.polylines(line, [np.round(pts * 16).astype(np.int32)], False, 0, 1, cv2.LINE_8, shift=4)
    dist = cv2.distanceTransform(line, cv2.DIST_L2, 5) * occupancy_map.resolution
    return occupancy_map.free & (dist <= radius)


def lane_cells(colour):
    """(H, W) bool: map colours nearer LANE_COLOUR than the brighter tile tone (by mean brightness)."""
    threshold = 0.5 * (np.mean(LANE_COLOUR) + max(np.mean(t) for t in TILE_COLOURS))
    return colour.astype(np.float32).mean(axis=2) > threshold


def _near(mask):
    """mask grown by one cell (8-neighbourhood)."""
    return cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0


def evaluate_ground_map(occupancy_map, texture, rng, speed=2.5, laps=1.0, camera_config=DepthCameraConfig(),
                        map_config=GroundMapConfig(), pose='amcl', coverage_radius=3.0, detector=None):
    """One simulated lap (see the module doc); returns a GroundMapResult.

    pose: 'truth' or 'amcl' (the perturbed pose); detector: None (the labels are the mask) or a callable
    (depth (H, W) -> (H, W) bool ground mask).
    """
    if pose not in ('truth', 'amcl'):
        raise ValueError(f"pose must be 'truth' or 'amcl', got {pose!r}")
    camera = DepthCamera(camera_config, RayCaster.from_map(occupancy_map), texture)
    _, poses = true_lap_poses(speed, camera_config.rate, laps)
    errors = (amcl_pose_errors(len(poses), camera_config.rate, rng) if pose == 'amcl'
              else np.zeros((len(poses), 3)))
    ground = GroundMap.like(occupancy_map, map_config)
    base_from_optical = camera_config.optical_to_base()
    intrinsics = camera.camera
    for truth, err in zip(poses, errors):  # one frame per step of the lap
        frame = camera.render(truth, rng)
        mask = frame.labels == LABEL_FLOOR if detector is None else detector(frame.depth)
        x, y, yaw = truth + err
        map_from_base = np.eye(4)
        map_from_base[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        map_from_base[:2, 3] = (x, y)
        ground.add_frame(mask, frame.rgb, frame.depth, intrinsics, map_from_base @ base_from_optical)
    figures = score_ground_map(ground.texture(), texture, occupancy_map, poses[:, :2], coverage_radius)
    return GroundMapResult(
        coverage=figures.coverage, colour_error=figures.colour_error, colour_error_rgb=figures.colour_error_rgb,
        lane_precision=figures.lane_precision, lane_recall=figures.lane_recall, frames=len(poses),
        region_cells=figures.region_cells, seen_cells=int(ground.seen.sum()),
        pose_error_rmse=float(np.sqrt(np.mean(np.sum(errors[:, :2] ** 2, axis=1)))),
        yaw_error_rmse=float(np.sqrt(np.mean(errors[:, 2] ** 2))), ground=ground, region=figures.region)


class GroundMapScore(NamedTuple):
    """The figures of a ground map against the floor texture (see the module doc)."""
    coverage: float
    colour_error: float
    colour_error_rgb: tuple
    lane_precision: float
    lane_recall: float
    region_cells: int
    region: np.ndarray  # (H, W) bool on the texture's grid


def score_ground_map(ground, texture, occupancy_map, path_xy, coverage_radius=3.0):
    """Score a ground map (a FloorTexture, valid = seen, on any grid) against the floor `texture` on the
    world's `occupancy_map` grid (the texture's), around the driven line `path_xy` (N, 2) [m].

    The ground map is read at the centres of the texture's cells (nearest cell), so a map on another grid
    (a SLAM map's) is scored in the world frame."""
    if texture.image.shape[:2] != occupancy_map.data.shape:
        raise ValueError(f'floor texture {texture.image.shape[:2]} and world map {occupancy_map.data.shape} differ in size')
    jj, ii = np.mgrid[0:texture.height, 0:texture.width]
    x, y = occupancy_map.map_to_world(ii + 0.5, jj + 0.5)
    gi, gj = ground.cells(x, y)
    inside = (gi >= 0) & (gi < ground.width) & (gj >= 0) & (gj < ground.height)
    gi, gj = np.clip(gi, 0, ground.width - 1), np.clip(gj, 0, ground.height - 1)
    seen = inside & ground.valid[gj, gi]
    colour = ground.image[gj, gi]
    region = driven_region(occupancy_map, np.asarray(path_xy, dtype=float), coverage_radius)
    floor_seen = seen & occupancy_map.free & texture.valid
    diff = np.abs(colour[floor_seen].astype(np.int16) - texture.image[floor_seen].astype(np.int16))
    per_channel = tuple(float(v) for v in diff.mean(axis=0)) if diff.size else (math.nan,) * 3
    painted = lane_mask(texture) & floor_seen
    found = lane_cells(colour) & floor_seen
    return GroundMapScore(
        coverage=float((seen & region).sum() / max(region.sum(), 1)), colour_error=float(np.mean(per_channel)),
        colour_error_rgb=per_channel,
        lane_precision=float((found & _near(painted)).sum() / max(found.sum(), 1)),
        lane_recall=float((painted & _near(found)).sum() / max(painted.sum(), 1)),
        region_cells=int(region.sum()), region=region)
