"""Fast checks of the slam and explorer nodes' helpers and start parameters (no ROS master needed)."""
import numpy as np
import pytest

from project4.control.explorer_config import ExplorerConfig
from project4.mapping.slam_config import SlamConfig
from project4.ros.explorer_node import float32_safe


def test_slam_start_pose_off_by_default_and_validated():
    assert SlamConfig().odom_in_map() is None
    start = SlamConfig(use_initial_pose=True, initial_pose_x=-3.5, initial_pose_y=12.0, initial_pose_a=0.5)
    np.testing.assert_allclose(start.odom_in_map(), [-3.5, 12.0, 0.5])
    with pytest.raises(ValueError, match='initial_pose_y'):
        SlamConfig(initial_pose_y=float('nan')).validate()


def test_steering_stays_within_the_limit_after_float32():
    for limit in (0.34, 0.1, 0.4189):
        for value in (10.0, -10.0, limit, -limit):
            out = float32_safe(value, limit)
            assert abs(float(np.float32(out))) <= limit
            assert abs(out) > limit - 1e-6
    assert float32_safe(0.2, 0.34) == 0.2


def test_explorer_wait_frame_validated():
    assert ExplorerConfig().validate().wait_for_frame == ''
    with pytest.raises(ValueError, match='wait_for_frame'):
        ExplorerConfig(wait_for_frame='a b').validate()


def test_explorer_config_keeps_the_follow_the_gap_checks():
    with pytest.raises(ValueError, match='gain'):
        ExplorerConfig(gain=0.0).validate()
    assert ExplorerConfig(wait_for_frame='map', laps=2).validate().laps == 2
