"""project4.control: following the planned path, without ROS.

- `speed_profile`: curvature-limited speed profile (lateral, acceleration and braking limits), `lap_time`.
- `pure_pursuit`: pure pursuit on a closed or open path with the profile's speeds.
- `mission`: the slam_main state machine (INIT, PATH_PLANNING, RUNNING, FINISH), laps, replanning, pose
  extrapolation with odometry, `MainConfig` (every parameter of the node).
- `obstacle_stop`: the stopping distance and whether the lidar sees an obstacle in the corridor of the path ahead.
- `pose_trust`: whether a pose's covariance is within the limits to drive on.
- `lap_metrics`: scoring a run (laps on the ground truth, footprint clearance, localization errors).
"""
