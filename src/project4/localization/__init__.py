"""Monte Carlo localization (AMCL): motion and sensor models, KLD-sampling, resampling, clustering.

Entry point: `AmclFilter` (particle_filter.py, whose docstring gives the API) with `AmclConfig`
(config.py: every ROS amcl parameter with its default); it takes a `LaserScan` (project4.laser_scan) and its
models through the `MotionModel` / `LaserModel` interfaces (models.py).
"""
from project4.localization.config import AmclConfig
from project4.localization.particle_filter import (LASER_MODELS, AmclFilter, Estimate, Mode, UpdateResult,
                                                   make_laser_model)
from project4.localization.models import LaserModel, MotionModel
from project4.localization.motion_models import ODOM_MODELS, make_odometry_model
from project4.laser_scan import LaserScan
from project4.localization.beams import Beams, scan_problem, select_beams

__all__ = ['AmclConfig', 'AmclFilter', 'Beams', 'Estimate', 'LASER_MODELS', 'LaserModel', 'LaserScan', 'Mode',
           'MotionModel', 'ODOM_MODELS', 'UpdateResult', 'make_laser_model', 'make_odometry_model', 'scan_problem', 'select_beams']
