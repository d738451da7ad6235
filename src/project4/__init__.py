"""project4: a pure-Python 1/10-scale racecar stack (simulate, map, localize, plan, drive).

The library is grouped by area; no module outside `project4.ros` imports rospy:

- `maps`: occupancy maps, map_server's YAML/PGM format, track drawing and random tracks.
- `sim`: the Box2D racecar, its lidar, encoders and IMU.
- `scan_matching`: PL-ICP laser odometry.
- `localization`: AMCL (motion and sensor models, KLD-sampling, clustering).
- `planning`, `control`: waypoints, car-like RRT, path tracking.
- `mapping`: dead reckoning and particle-filter SLAM.
- `datasets`: readers for the real robot logs used in tests and replay tools.
- `ros`: the thin ROS layer (node classes, message conversions, parameters).
"""
