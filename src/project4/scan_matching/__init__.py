"""PL-ICP laser odometry (the laser_scan_matcher of project4).

- `config`: LaserScanMatcherConfig, laser_scan_matcher's parameters and defaults.
- `correspondences`: scan points, per-keyframe line fits (normals), nearest-line search.
- `plicp`: the point-to-line ICP core (robust weights, degeneracy handling, covariance).
- `keyframe_odometry`: KeyframeOdometry, prediction + keyframes + fallbacks, scan by scan.
- `prediction_inputs`: IMU yaw-rate and wheel-odometry buffers giving the motion between two scans.
- `evaluation`: simulated laps of the course track and drift figures (tools/eval_scan_matcher).
"""
from project4.scan_matching.config import LaserScanMatcherConfig
from project4.laser_scan import LaserScan
from project4.scan_matching.keyframe_odometry import KeyframeOdometry, OdometryUpdate
from project4.scan_matching.plicp import MatchResult, match

__all__ = ['KeyframeOdometry', 'LaserScanMatcherConfig', 'MatchResult', 'LaserScan', 'OdometryUpdate', 'match']
