# simulator node; defaults (and every other parameter) in project4.sim.config.SimulatorConfig.
# Values here override them; launch/simulator.launch sets map_file, the start pose, real_time_factor and
# publish_odom_tf from its args.
physics_rate: 200.0          # [Hz] Box2D steps per simulated second (>= 200)
# car: MIT racecar
wheelbase: 0.325             # [m]
track: 0.2                   # [m]
wheel_radius: 0.05           # [m]
max_steering_angle: 0.34     # [rad]
max_steering_rate: 3.0       # [rad/s]
max_speed: 5.0               # [m/s]
min_speed: -1.0              # [m/s] reverse
max_accel: 4.0               # [m/s^2]
max_decel: 6.0               # [m/s^2]
tire_friction: 0.9           # caps lateral grip: the car slides when cornering too fast
cmd_timeout: 0.5             # [s] sim time
# lidar (Hokuyo): 1081 beams over +-135 deg, 0.1-10 m, 40 Hz; no return / dropout reads +inf
scan_rate: 40.0
range_noise_std: 0.01        # [m]
dropout_probability: 0.001
# rear wheel encoders and IMU
encoder_rate: 50.0           # [Hz]
encoder_ticks_per_rev: 1024
encoder_slip_std: 0.01
encoder_velocity_noise_std: 0.05   # [rad/s]
imu_rate: 100.0              # [Hz]
imu_gyro_noise_std: 0.005    # [rad/s]
imu_gyro_bias: 0.002         # [rad/s]
imu_accel_noise_std: 0.05    # [m/s^2]
imu_accel_bias_x: 0.02       # [m/s^2]
imu_accel_bias_y: -0.02      # [m/s^2]
ground_truth_rate: 50.0      # [Hz]
