"""Fast checks of the slam and explorer nodes' own helpers (no ROS master needed)."""
import numpy as np
import pytest

from project4.ros.explorer_node import ExplorerStartConfig, float32_safe
from project4.ros.slam_node import SlamStartConfig


def test_slam_start_pose_off_by_default_and_validated():
    assert SlamStartConfig().odom_in_map() is None
    start = SlamStartConfig(use_initial_pose=True, initial_pose_x=-3.5, initial_pose_y=12.0, initial_pose_a=0.5)
    np.testing.assert_allclose(start.odom_in_map(), [-3.5, 12.0, 0.5])
    with pytest.raises(ValueError, match='initial_pose_y'):
        SlamStartConfig(initial_pose_y=float('nan')).validate()


def test_steering_stays_within_the_limit_after_float32():
    for limit in (0.34, 0.1, 0.4189):
        for value in (10.0, -10.0, limit, -limit):
            out = float32_safe(value, limit)
            assert abs(float(np.float32(out))) <= limit
            assert abs(out) > limit - 1e-6
    assert float32_safe(0.2, 0.34) == 0.2


def test_explorer_wait_frame_validated():
    assert ExplorerStartConfig().validate().wait_for_frame == ''
    with pytest.raises(ValueError, match='wait_for_frame'):
        ExplorerStartConfig(wait_for_frame='a b').validate()
