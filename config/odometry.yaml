# odometry node (wheel-encoder + IMU dead reckoning); defaults in project4.mapping.dead_reckoning.OdometryConfig.
wheel_radius: 0.05          # [m] course car
wheel_separation: 0.2       # [m] rear track
slip_factor: 1.0            # c: dtheta = (ds_r - ds_l) / (c * wheel_separation); calibrate with tools/calibrate_odometry
use_imu: false              # true: heading from the gyro yaw rate, distance from the wheels
odom_frame: odom
base_frame: base_link
publish_tf: true
left_wheel_joint: rear_left_wheel
right_wheel_joint: rear_right_wheel
integration: end            # end | midpoint | arc
