# slam_main (the course's main node): every parameter not set here keeps its default
# (project4.control.mission.MainConfig). map_file and the start pose come from launch/project4.launch.
margin: 5            # [px] RRT collision margin (course)
K: 500               # RRT iterations (course)
MaxStep: 2.0         # [m] (course)
waypoint_margin: 24  # [px] (course)
max_alpha: 0.2       # [rad]
rate: 60.0           # [Hz]
v_max: 4.5           # [m/s]
a_lat_max: 4.0       # [m/s^2]
a_accel: 3.0
a_decel: 4.0
cmd_accel: 3.0
path_clearance: 0.4  # [m] clearance of the smoothed path
