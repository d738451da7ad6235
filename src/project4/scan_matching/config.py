"""Every parameter of the scan matcher, with laser_scan_matcher's names (ros-perception/scan_tools).

Parameter names and defaults follow laser_scan_matcher (and the CSM options it forwards), so a launch or
YAML file written for it loads here. The parameters fall in three groups:

- used with the same meaning: frames, `use_odom`, keyframes, outputs (publish_*),
  `max_iterations`, `max_correspondence_dist`, `epsilon_xy`, `epsilon_theta`, `sigma`,
  `clustering_threshold` (a gap between consecutive points that ends a fitted line),
  `use_point_to_line_distance` (0: point-to-point ICP), `position_covariance` /
  `orientation_covariance` (floors added to the published covariance).
- used with a documented change of meaning:
  `use_imu` -- the yaw prediction integrates the Imu's angular_velocity.z (laser_scan_matcher differences
  its orientation); an IMU that fills only the orientation gives no prediction here.
  `use_vel` -- constant-velocity prediction from the last matched motion (laser_scan_matcher reads a
  `vel` Twist topic instead; default True here, because a zero-motion prediction is what makes
  scan-only matching collapse in long corridors).
  `max_linear_correction` [m], `max_angular_correction_deg` [deg] -- the largest accepted difference
  between the match and the prediction; beyond it the match is refused and the prediction used.
  `use_corr_tricks` -- 1: search the keyframe beams around each point's projected bearing (Censi's
  use of the angular order; `corr_search_window` beams each side); 0: exact k-d tree nearest point.
  `outliers_adaptive_order`, `outliers_adaptive_mult` -- the robust residual scale is the
  `outliers_adaptive_order` quantile of |residual| (normalised to a Gaussian sigma), and each
  correspondence gets the Cauchy weight 1 / (1 + (r / (outliers_adaptive_mult * scale))^2) instead
  of a hard percentile cut.
- accepted with no effect (`ACCEPTED_WITHOUT_EFFECT`; the node logs those that are set):
  `use_cloud_input` and the cloud_* options, `outliers_maxPerc` (a fixed-percentile trim drops the few
  correspondences that carry the motion along a corridor), `restart*`, `do_alpha_test*`,
  `do_visibility_test`, `orientation_neighbourhood` (lines are fitted over `normal_fit_length` metres
  instead), `outliers_remove_doubles`, `debug_verify_tricks`, `use_ml_weights`, `use_sigma_weights`,
  `stamped_vel`, `do_compute_covariance` (a covariance is always computed: it is cheap).

project4 extensions (not in laser_scan_matcher): `min_correspondences`, `max_residual`,
`degeneracy_min_eigenvalue`, `degeneracy_length`, `velocity_smoothing`, `normal_fit_length`,
`corr_search_window`, `odom_topic`, `publish_odom`: see the field comments.
"""
from dataclasses import dataclass, fields

import numpy as np

ACCEPTED_WITHOUT_EFFECT = (
    'use_cloud_input', 'cloud_range_min', 'cloud_range_max', 'cloud_res', 'outliers_maxPerc',
    'restart', 'restart_threshold_mean_error', 'restart_dt', 'restart_dtheta',
    'do_alpha_test', 'do_alpha_test_thresholdDeg', 'do_visibility_test', 'outliers_remove_doubles',
    'debug_verify_tricks', 'use_ml_weights', 'use_sigma_weights', 'stamped_vel', 'do_compute_covariance',
    'orientation_neighbourhood',
)


@dataclass(frozen=True)
class LaserScanMatcherConfig:
    """Parameters of the PL-ICP laser odometry (laser_scan_matcher's names; units in the comments)."""

    # Frames
    base_frame: str = 'base_link'       # the robot base frame: the published pose is its pose
    fixed_frame: str = 'world'          # laser_scan_matcher's default; project4's launch sets 'odom'

    # Prediction sources (priority for rotation: imu > odom > constant velocity > zero;
    # for translation: odom > constant velocity > zero)
    use_imu: bool = True                # yaw rate of sensor_msgs/Imu on `imu/data`
    use_odom: bool = True               # nav_msgs/Odometry on `odom_topic` (see below)
    use_vel: bool = True                # constant velocity from the last matched motion (see module doc)
    use_cloud_input: bool = False       # accepted, no effect (laser_scan_matcher: PointCloud input)
    cloud_range_min: float = 0.1        # [m] accepted, no effect (PointCloud input)
    cloud_range_max: float = 50.0       # [m] accepted, no effect (PointCloud input)
    cloud_res: float = 0.05             # [m] accepted, no effect (PointCloud input)
    stamped_vel: bool = False           # accepted, no effect (laser_scan_matcher: the vel topic is stamped)

    # Keyframes: a new keyframe after this much motion since the last one; 0 = match scan to scan
    kf_dist_linear: float = 0.10        # [m] translation since the keyframe that makes a new one
    kf_dist_angular: float = 0.175      # [rad] rotation since the keyframe that makes a new one (10 deg)

    # Outputs
    publish_tf: bool = True             # broadcast fixed_frame -> base_frame
    publish_pose: bool = True           # geometry_msgs/Pose2D on pose2D
    publish_pose_stamped: bool = False  # geometry_msgs/PoseStamped on pose_stamped
    publish_pose_with_covariance: bool = False          # PoseWithCovariance on pose_with_covariance
    publish_pose_with_covariance_stamped: bool = False  # ... Stamped on pose_with_covariance_stamped
    position_covariance: tuple = (1e-9, 1e-9, 1e-9)     # [m^2] floor added to x, y, z variances
    orientation_covariance: tuple = (1e-9, 1e-9, 1e-9)  # [rad^2] floor added to roll, pitch, yaw

    # ICP
    max_iterations: int = 10            # most ICP iterations per match
    max_correspondence_dist: float = 0.3    # [m] farthest reference point a reading may pair with
    max_angular_correction_deg: float = 45.0  # [deg] largest accepted |match - prediction| in yaw
    max_linear_correction: float = 0.50     # [m] largest accepted |match - prediction| in position
    epsilon_xy: float = 0.000001        # [m] stop when the step is below both epsilons
    epsilon_theta: float = 0.000001     # [rad] stop when the rotation step is below this (and xy's below epsilon_xy)
    sigma: float = 0.010                # [m] range noise; sigma / 2 floors the robust residual scale
    use_corr_tricks: int = 1            # 1: search beams around the projected bearing; 0: k-d tree nearest point
    restart: int = 0                    # accepted, no effect (CSM: restart the match from a perturbed guess)
    restart_threshold_mean_error: float = 0.01  # accepted, no effect (CSM restart)
    restart_dt: float = 1.0             # [m] accepted, no effect (CSM restart)
    restart_dtheta: float = 0.1         # [rad] accepted, no effect (CSM restart)
    clustering_threshold: float = 0.25  # [m] a gap this large between consecutive points ends a line
    orientation_neighbourhood: int = 20  # accepted; line fits use normal_fit_length instead
    use_point_to_line_distance: int = 1  # 0 = point-to-point ICP
    do_alpha_test: int = 0              # accepted, no effect (CSM: discard correspondences by the normals' angle)
    do_alpha_test_thresholdDeg: float = 20.0  # [deg] accepted, no effect (CSM alpha test)
    outliers_maxPerc: float = 0.90      # accepted, no effect (CSM: keep this fraction of the best correspondences)
    outliers_adaptive_order: float = 0.7  # quantile of |residual| giving the robust scale
    outliers_adaptive_mult: float = 2.0   # Cauchy weight width, in robust scales
    do_visibility_test: int = 0         # accepted, no effect (CSM visibility test)
    outliers_remove_doubles: int = 1    # accepted, no effect (CSM: one reading per reference point)
    do_compute_covariance: int = 0      # accepted, no effect (a covariance is always computed)
    debug_verify_tricks: int = 0        # accepted, no effect (CSM debugging)
    use_ml_weights: int = 0             # accepted, no effect (CSM: weights from the ML error)
    use_sigma_weights: int = 0          # accepted, no effect (CSM: weights from per-reading sigma)

    # project4 extensions
    min_correspondences: int = 40       # fewer weighted correspondences than this: match failed
    max_residual: float = 0.05          # [m] weighted RMS point-to-line residual above this: failed
    degeneracy_min_eigenvalue: float = 5.0   # information [effective points] below which a direction
    #                                          keeps the prediction (e.g. along a featureless corridor)
    degeneracy_length: float = 1.0      # [m] scales yaw against translation in the degeneracy test
    velocity_smoothing: float = 0.3     # [s] time constant of the low-pass on the matched velocity (use_vel)
    normal_fit_length: float = 0.4      # [m] longest window along the scan a reference line is fitted to
    corr_search_window: int = 6         # beams searched each side of the projected bearing (use_corr_tricks)
    odom_topic: str = 'wheel_odom'      # wheel-odometry input topic (the node publishes its own on `odom`)
    publish_odom: bool = True           # nav_msgs/Odometry on `odom`

    def validate(self):
        """Raise ValueError naming the first parameter whose value is out of range."""
        positive = ('max_correspondence_dist', 'max_angular_correction_deg', 'max_linear_correction',
                    'epsilon_xy', 'epsilon_theta', 'sigma', 'clustering_threshold', 'max_residual',
                    'outliers_adaptive_mult', 'degeneracy_length', 'normal_fit_length')
        for name in positive:
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f'laser_scan_matcher parameter {name} must be > 0, got {value!r}')
        for name in ('kf_dist_linear', 'kf_dist_angular', 'degeneracy_min_eigenvalue', 'velocity_smoothing'):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f'laser_scan_matcher parameter {name} must be >= 0, got {value!r}')
        if not 0.0 < self.outliers_adaptive_order < 1.0:
            raise ValueError('laser_scan_matcher parameter outliers_adaptive_order must be in (0, 1), '
                             f'got {self.outliers_adaptive_order!r}')
        if self.max_iterations < 1:
            raise ValueError(f'laser_scan_matcher parameter max_iterations must be >= 1, got {self.max_iterations!r}')
        if self.orientation_neighbourhood < 2:
            raise ValueError('laser_scan_matcher parameter orientation_neighbourhood must be >= 2, '
                             f'got {self.orientation_neighbourhood!r}')
        if self.min_correspondences < 3:
            raise ValueError('laser_scan_matcher parameter min_correspondences must be >= 3, '
                             f'got {self.min_correspondences!r}')
        for name in ('position_covariance', 'orientation_covariance'):
            value = getattr(self, name)
            if len(value) != 3 or not all(np.isfinite(v) and v >= 0 for v in value):
                raise ValueError(f'laser_scan_matcher parameter {name} must be 3 values >= 0, got {value!r}')
        if not self.base_frame or not self.fixed_frame:
            raise ValueError('laser_scan_matcher parameters base_frame and fixed_frame must not be empty')
        return self

    @classmethod
    def parameter_names(cls):
        """All parameter names, in declaration order."""
        return tuple(f.name for f in fields(cls))
