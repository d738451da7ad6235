# laser_scan_matcher (PL-ICP laser odometry); every default lives in
# project4.scan_matching.config.LaserScanMatcherConfig, this file only overrides. Names as ros-perception's
# laser_scan_matcher, so its YAML files load too (unused ones are accepted and logged).
# launch/laser_scan_matcher.launch sets use_imu, use_odom, use_vel, publish_tf and odom_topic from its args
# (use_imu, use_odom, use_vel, publish_tf, wheel_odom_topic), so they are not set here.
fixed_frame: odom
base_frame: base_link
kf_dist_linear: 0.10       # [m]
kf_dist_angular: 0.175     # [rad]
publish_pose: true
publish_odom: true
max_iterations: 10
max_correspondence_dist: 0.3      # [m]
max_linear_correction: 0.3        # [m] largest accepted |match - prediction| per scan
max_angular_correction_deg: 20.0  # [deg]
epsilon_xy: 0.0001                # [m] 0.1 mm: further steps change nothing measurable, and cost time
epsilon_theta: 0.0001             # [rad]
sigma: 0.01                       # [m] range noise of the Hokuyo (and the simulator)
outliers_adaptive_order: 0.7
outliers_adaptive_mult: 2.0
degeneracy_min_eigenvalue: 5.0    # [effective correspondences] weaker directions keep the prediction
