# slam (project4.ros.slam_node): overrides of project4.mapping.slam_config.SlamConfig (every default lives
# there; names as slam_gmapping's private parameters) for the course track. launch/slam.launch also sets the
# motion noise and degeneracy_min_eigenvalue for the scan-matcher odometry source, and the start pose.
map_update_interval: 2.0
ymin: -15.0       # the track is 27 m long in y: start the map that big instead of growing it twice
ymax: 15.0
