"""GroundDetectionConfig: every parameter of the ground detector, its floor prior and its scan, with defaults."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEPTH_FORMATS = ('depth', 'kinect_disparity')


@dataclass(frozen=True)
class GroundDetectionConfig:
    """Ground detection from a depth image (project4.perception.ground_detection) and its ROS node.

    The mount defaults are the simulator's front camera (base_link <- camera_link: 0.365 m ahead, 0.12 m up,
    pitched down 15 deg); the floor is base_link's z = 0 plane (REP 105's base_footprint).
    """
    # Ground pixels
    max_ground_angle: float = 0.26       # [rad] largest angle between a ground pixel's normal and the plane's
    max_ground_height: float = 0.02      # [m] largest |height| of a ground pixel above the fitted plane
    normal_radius: int = 2               # [px] box half-size of the smoothed points the normals differentiate
    min_normal_support: float = 0.5      # least share of valid pixels in a normal's box windows
    # Plane fit (RANSAC, then IRLS), seeded from the prior
    ransac_iterations: int = 64          # plane hypotheses per frame
    ransac_threshold: float = 0.02       # [m] |distance| of a RANSAC inlier to the hypothesis
    ransac_stride: int = 4               # [px] pixel step of the candidate points (both image axes)
    irls_iterations: int = 4             # Tukey-weighted least-squares refinements of the best hypothesis
    min_plane_points: int = 50           # fewer candidate (or inlier) points: the prior plane is kept
    prior_max_angle: float = 0.17        # [rad] gate: how far the fitted normal may tilt from the prior's
    prior_max_offset: float = 0.10       # [m] gate: how far the fitted camera height may move from the prior's
    # The mount prior (used when use_tf_mount is false or the tf is not there)
    use_tf_mount: bool = True            # read base_link -> camera optical frame from tf once
    camera_x: float = 0.365              # [m] camera_link in base_link
    camera_y: float = 0.0                # [m] camera_link's lateral offset in base_link
    camera_height: float = 0.12          # [m] above the floor
    camera_pitch: float = 0.2618         # [rad] positive looks down
    camera_roll: float = 0.0             # [rad] about the optical axis
    camera_yaw: float = 0.0              # [rad] left of the car's heading
    # Input
    depth_format: str = 'depth'          # 'depth' (32FC1 m / 16UC1 mm) or 'kinect_disparity' (16UC1 raw Kinect v1)
    min_depth: float = 0.1               # [m] nearer readings are invalid
    max_depth: float = 8.0               # [m] farther readings are invalid
    # Obstacle scan (depthimage_to_laserscan-like, in base_link)
    scan_min_height: float = 0.05        # [m] lowest obstacle point above the floor plane that the scan keeps
    scan_max_height: float = 0.5         # [m] highest
    scan_angle_increment: float = 0.005  # [rad] angular bin width
    scan_range_min: float = 0.1          # [m] from base_link's origin, in its xy plane
    scan_range_max: float = 8.0          # [m] farthest obstacle point the scan keeps
    # Node
    base_frame: str = 'base_link'        # the frame of the obstacle scan and of the mount
    tf_timeout: float = 1.0              # [s] wait for the camera's tf
    publish_overlay: bool = True         # ground_detection/overlay (mask over colour) for rviz
    random_seed: int = -1                # RANSAC's generator (-1: from entropy)
    warn_period: float = 5.0             # [s] throttle of warnings per kind

    def validate(self) -> "GroundDetectionConfig":
        """Raise ValueError naming the first bad parameter."""
        def check(name, ok, what):
            value = getattr(self, name)
            if not ok(value):
                raise ValueError(f'{name} must be {what}, got {value!r}')

        finite = np.isfinite
        for name in ('max_ground_height', 'ransac_threshold', 'prior_max_offset', 'min_depth', 'max_depth',
                     'scan_angle_increment', 'scan_range_max', 'tf_timeout'):
            check(name, lambda v: finite(v) and v > 0, '> 0')
        for name in ('max_ground_angle', 'prior_max_angle'):
            check(name, lambda v: finite(v) and 0 < v < np.pi / 2, 'in (0, pi/2) rad')
        for name in ('normal_radius', 'ransac_iterations', 'ransac_stride'):
            check(name, lambda v: v >= 1, '>= 1')
        check('irls_iterations', lambda v: v >= 0, '>= 0')
        check('min_plane_points', lambda v: v >= 3, '>= 3')
        check('min_normal_support', lambda v: 0 < v <= 1, 'in (0, 1]')
        check('warn_period', lambda v: finite(v) and v >= 0, '>= 0')
        check('scan_range_min', lambda v: finite(v) and v >= 0, '>= 0')
        for name in ('camera_x', 'camera_y', 'camera_height', 'camera_pitch', 'camera_roll', 'camera_yaw',
                     'scan_min_height', 'scan_max_height'):
            check(name, finite, 'finite')
        check('camera_height', lambda v: v > 0, '> 0 (above the floor)')
        check('depth_format', lambda v: v in DEPTH_FORMATS, f'one of {DEPTH_FORMATS}')
        check('base_frame', bool, 'a frame name')
        if self.max_depth <= self.min_depth:
            raise ValueError(f'max_depth must be > min_depth, got {self.max_depth!r} <= {self.min_depth!r}')
        if self.scan_range_max <= self.scan_range_min:
            raise ValueError(f'scan_range_max must be > scan_range_min, got {self.scan_range_max!r}')
        if self.scan_max_height <= self.scan_min_height:
            raise ValueError(f'scan_max_height must be > scan_min_height, got {self.scan_max_height!r}')
        return self
