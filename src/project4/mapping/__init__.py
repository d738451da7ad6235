"""project4.mapping: building maps without ROS.

- `dead_reckoning`, `calibration`: wheel-encoder + IMU odometry (`DeadReckoner`) and its calibration.
- `slam`, `slam_config`: GMapping-style particle-filter SLAM (`ParticleSlam`, `SlamConfig`) on a
  `log_odds_grid`, with `scan_correlation` (scan-to-map matching), `wide_search`, `loop_closure` and
  `pose_graph`.
- `ground_map`: the ground (floor texture) map laid from a depth camera's ground pixels.
- `trajectory_error`, `relation_error`, `map_agreement`: scoring a trajectory (ATE / RPE, Kuemmerle et al.'s
  relation metric) and a map.
- `simulated_lap`: a simulated lap of a track as a log, for tests and benchmarks.
"""
from project4.mapping.dead_reckoning import DeadReckoner, OdometryConfig, dead_reckon
from project4.mapping.calibration import calibrate
from project4.mapping.slam import ParticleSlam, SlamInputError, SlamOdomJump, SlamTimeJump
from project4.mapping.slam_config import SlamConfig
from project4.mapping.log_odds_grid import LogOddsGrid
from project4.mapping.pose_graph import PoseGraph
from project4.mapping.ground_map import GroundMap, GroundMapConfig
from project4.mapping.trajectory_error import absolute_error, relative_error
from project4.mapping.relation_error import load_relations, relation_error
from project4.mapping.map_agreement import wall_agreement
from project4.mapping.simulated_lap import SimulatedLap, simulate_lap

__all__ = ['absolute_error', 'calibrate', 'dead_reckon', 'DeadReckoner', 'GroundMap', 'GroundMapConfig',
           'load_relations', 'LogOddsGrid', 'OdometryConfig', 'ParticleSlam', 'PoseGraph', 'relation_error',
           'relative_error', 'simulate_lap', 'SimulatedLap', 'SlamConfig', 'SlamInputError', 'SlamOdomJump',
           'SlamTimeJump', 'wall_agreement']
