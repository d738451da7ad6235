# slam_main (the course's main node): every default lives in project4.control.mission.MainConfig (the
# course's margin 5, K 500, MaxStep 2.0, waypoint_margin 24, ...); this file holds only overrides of them
# (none at present). map_file and the start pose come from launch/project4.launch.
