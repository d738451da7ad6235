"""project4.datasets: readers for the real robot logs (each raises a DatasetError naming file, place and value).

- `laser_log.LaserLog`: scans with the odometry pose at each scan, what localization replays take
  (`cmu_wean`, `rosbag2_scans` give one).
- `carmen`, `killian`, `mines`: CARMEN logs, MIT Killian Court, Colorado School of Mines.
- `ese650`: the UPenn ESE650 wheel encoders and IMU.
- `rgbd`: RGB-D frames (TUM and slambook layouts).
"""
from project4.datasets.errors import DatasetError
from project4.datasets.laser_log import LaserLog, LogFormatError
from project4.datasets.carmen import CarmenLog, load_carmen
from project4.datasets.cmu_wean import read_wean_log, read_wean_map
from project4.datasets.killian import KillianLog, load_killian
from project4.datasets.mines import MinesLog, load_mines
from project4.datasets.ese650 import load_set
from project4.datasets.rgbd import RgbdFrame, load_slambook_frames, load_tum_frame
from project4.datasets.rosbag2_scans import read_rosbag2_laser_log

__all__ = ['CarmenLog', 'DatasetError', 'KillianLog', 'LaserLog', 'load_carmen', 'load_killian', 'load_mines',
           'load_set', 'load_slambook_frames', 'load_tum_frame', 'LogFormatError', 'MinesLog',
           'read_rosbag2_laser_log', 'read_wean_log', 'read_wean_map', 'RgbdFrame']
