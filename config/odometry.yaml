# odometry node (wheel-encoder + IMU dead reckoning): every default lives in
# project4.mapping.dead_reckoning.OdometryConfig; this file holds only overrides of them (none at present;
# tools/calibrate_odometry prints wheel_separation / slip_factor lines to add here).
# launch/odometry.launch sets use_imu, publish_tf and slip_factor from its args (so they are not set here);
# launch/localization.launch (odom:=wheel) loads this file alone, so there they keep their defaults.
