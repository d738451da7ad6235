# simulator node: every default (the MIT racecar, the Hokuyo lidar, encoders, IMU) lives in
# project4.sim.config.SimulatorConfig; this file holds only overrides of them (none at present).
# launch/simulator.launch sets map_file, the start pose (initial_pose_x/y/a), real_time_factor,
# publish_odom_tf and random_seed from its args.
