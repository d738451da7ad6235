"""project4.sim: the racecar simulator without ROS (Box2D world, car, lidar, encoders, IMU).

- `config.SimulatorConfig`: every parameter and its default.
- `walls`: a map's occupied + unknown cells merged into few rectangles (Box2D) and boundary segments.
- `lidar`: exact vectorized ray casting (`RayCaster`, `cast_rays`) and the noisy `Lidar` model.
- `vehicle`: the Box2D car (Ackermann steering, actuator limits, tire friction).
- `sensors`: wheel encoders and IMU.
- `simulator.Simulator`: the stepping core the ROS node and the benchmarks drive (import it from
  `project4.sim.simulator`; this package's top level stays free of Box2D for offline ray casting).
"""
from project4.sim.config import SimulatorConfig
from project4.sim.lidar import Lidar, LidarModel, RayCaster, cast_rays, scan_angles
from project4.sim.walls import WallGeometry

__all__ = ['Lidar', 'LidarModel', 'RayCaster', 'SimulatorConfig', 'WallGeometry', 'cast_rays',
           'scan_angles']
