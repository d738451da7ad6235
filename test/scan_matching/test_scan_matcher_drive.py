"""A short seeded drive on the course track: drift within the targets (1 % of distance, 1 deg / 10 m)."""
import numpy as np
import pytest

from project4.scan_matching.evaluation import Trajectory, course_lap, course_walls, load_yaml_config, \
    run_odometry, simulate_sensors
from project4.testing import seeded_rng


@pytest.fixture(scope='module')
def drive():
    lap = course_lap(speed=2.5, rate=40.0)
    n = 160                                          # 4 s, 10 m: the top straight and the first corner
    trajectory = Trajectory(lap.times[:n], lap.poses[:n])
    sensors = simulate_sensors(trajectory, course_walls(), seeded_rng(42))
    return trajectory, sensors


@pytest.mark.parametrize('use_imu,use_odom', [(False, False), (True, False), (True, True)])
def test_short_drive_drift(drive, use_imu, use_odom):
    trajectory, sensors = drive
    r = run_odometry(trajectory, sensors, load_yaml_config(), use_imu, use_odom)
    assert 9.0 < r.distance < 11.0
    assert r.drift_percent < 1.0
    assert r.heading_drift_deg_per_10m < 1.0
    assert r.max_error < 0.1
    assert r.fallbacks == 0

