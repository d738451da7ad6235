"""project4.planning: the main node's planning, without ROS.

- `map_rotation`: the course's rotated map matrix (i along x, j along y) and its coordinates, for any map.
- `waypoints`: set_waypoints for an arbitrary circuit (loop through the start around an obstacle, from the
  map's clearance), `centre_line` for the reference lap.
- `rrt`: the car-like RRT (bicycle arcs, margin-dilated collision checks), `plan_through` the waypoints.
- `smoothing`: elastic-band smoothing of a closed path under clearance and curvature limits.
- `polyline`: resampling and curvature of closed polylines.
- `circuit`: the whole pipeline, `plan_circuit(rot, start)`.
"""
