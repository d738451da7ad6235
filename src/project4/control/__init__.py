"""project4.control: following the planned path, without ROS.

- `speed_profile`: curvature-limited speed profile (lateral, acceleration and braking limits), `lap_time`.
- `pure_pursuit`: pure pursuit on a closed or open path with the profile's speeds.
- `mission`: the slam_main state machine (INIT, PATH_PLANNING, RUNNING, FINISH), laps, replanning, pose
  extrapolation with odometry, `MainConfig` (every parameter of the node).
- `obstacle_stop`: the stopping distance and whether the lidar sees an obstacle in the corridor of the path ahead.
- `pose_trust`: whether a pose's covariance is within the limits to drive on.
- `follow_the_gap`, `explorer_config`: the reactive driver that laps a track while SLAM maps it.
- `lap_metrics`: scoring a run (laps on the ground truth, footprint clearance, localization errors).
"""
from project4.control.speed_profile import SpeedProfileConfig, lap_time, speed_profile
from project4.control.pure_pursuit import Command, PurePursuit, PurePursuitConfig
from project4.control.mission import LapMission, MainConfig, PoseExtrapolator, State
from project4.control.pose_trust import pose_std, pose_trusted
from project4.control.follow_the_gap import FollowTheGapConfig, LapCounter, follow_the_gap
from project4.control.explorer_config import ExplorerConfig
from project4.control.lap_metrics import count_laps, localization_errors, min_clearance

__all__ = ['Command', 'count_laps', 'ExplorerConfig', 'follow_the_gap', 'FollowTheGapConfig', 'lap_time',
           'LapCounter', 'LapMission', 'localization_errors', 'MainConfig', 'min_clearance', 'pose_std',
           'pose_trusted', 'PoseExtrapolator', 'PurePursuit', 'PurePursuitConfig', 'speed_profile',
           'SpeedProfileConfig', 'State']
