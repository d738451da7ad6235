"""project4.planning: the main node's planning, without ROS.

- `map_rotation`: the course's rotated map matrix (i along x, j along y) and its coordinates, for any map.
- `waypoints`: set_waypoints for an arbitrary circuit (loop through the start around an obstacle, from the
  map's clearance), `centre_line` for the reference lap.
- `rrt`: the car-like RRT (bicycle arcs, margin-dilated collision checks), `plan_through` the waypoints.
- `smoothing`: elastic-band smoothing of a closed path under clearance and curvature limits.
- `racing_line`: a minimum-curvature line within the corridor.
- `polyline`: resampling and curvature of closed polylines.
- `circuit`: the whole pipeline, `plan_circuit(rot, start)`.
"""
from project4.planning.map_rotation import RotatedMap
from project4.planning.waypoints import WaypointConfig, WaypointError, Waypoints, centre_line, set_waypoints
from project4.planning.rrt import PlanningError, RRTConfig, plan_through
from project4.planning.smoothing import SmoothingConfig, smooth_closed_path
from project4.planning.racing_line import RacingLineConfig, min_curvature_line
from project4.planning.circuit import Circuit, plan_circuit

__all__ = ['centre_line', 'Circuit', 'min_curvature_line', 'plan_circuit', 'plan_through', 'PlanningError',
           'RacingLineConfig', 'RotatedMap', 'RRTConfig', 'set_waypoints', 'smooth_closed_path', 'SmoothingConfig',
           'WaypointConfig', 'WaypointError', 'Waypoints']
