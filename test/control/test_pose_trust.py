"""The trust gate: the largest position std over all directions, and the yaw std, against the limits."""
import numpy as np
import pytest

from project4.control.pose_trust import pose_std, pose_trusted


def test_std_is_the_largest_over_directions():
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s], [s, c]])
    xy = rot @ np.diag([0.3 ** 2, 0.05 ** 2]) @ rot.T                 # 0.3 m along a diagonal corridor
    cov3 = np.zeros((3, 3))
    cov3[:2, :2], cov3[2, 2] = xy, 0.02 ** 2
    std_xy, std_yaw = pose_std(cov3)
    assert std_xy == pytest.approx(0.3) and std_yaw == pytest.approx(0.02)
    cov6 = np.zeros((6, 6))
    cov6[:2, :2], cov6[5, 5] = xy, 0.02 ** 2
    assert pose_std(cov6.ravel()) == pytest.approx((0.3, 0.02))       # ROS's row-major 36 values


def test_trusted_within_the_limits_only():
    cov = np.diag([0.1 ** 2, 0.1 ** 2, 0.05 ** 2])
    assert pose_trusted(cov, 0.25, 0.1)
    assert not pose_trusted(cov, 0.05, 0.1)
    assert not pose_trusted(cov, 0.25, 0.01)
    assert not pose_trusted(np.full((3, 3), np.nan), 0.25, 0.1)
    with pytest.raises(ValueError, match='3x3 or 6x6'):
        pose_std(np.zeros(4))
