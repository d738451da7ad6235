"""The one covariance packer and the one quaternion -> yaw, as the nodes use them (no ROS master needed)."""
import numpy as np
from geometry_msgs.msg import Quaternion

from project4.geometry import yaw_from_quaternion
from project4.ros.conversions import covariance_3x3_to_6x6, covariance_6x6_to_3x3, quaternion_to_yaw, \
    yaw_to_quaternion
from project4.ros.odometry_node import twist_covariance_6x6
from project4.ros.scan_matcher_node import pose_covariance_36
from project4.scan_matching.config import LaserScanMatcherConfig

COV3 = np.array([[0.04, 0.01, 0.002], [0.01, 0.09, -0.003], [0.002, -0.003, 0.01]])


def test_packer_places_x_y_yaw_and_the_unobserved_diagonal():
    full = np.asarray(covariance_3x3_to_6x6(COV3)).reshape(6, 6)
    np.testing.assert_array_equal(covariance_6x6_to_3x3(full.ravel()), COV3)
    assert full[0, 5] == 0.002 and full[5, 1] == -0.003 and np.count_nonzero(full) == 9
    big = np.asarray(covariance_3x3_to_6x6(COV3, unobserved=1e6)).reshape(6, 6)
    assert np.diag(big).tolist() == [0.04, 0.09, 1e6, 1e6, 1e6, 0.01] and np.count_nonzero(big) == 12


def test_scan_matcher_pose_covariance_adds_the_floors():
    cfg = LaserScanMatcherConfig(position_covariance=(0.1, 0.2, 0.3), orientation_covariance=(0.4, 0.5, 0.6))
    full = np.asarray(pose_covariance_36(COV3, cfg)).reshape(6, 6)
    np.testing.assert_allclose(np.diag(full), [0.14, 0.29, 1e6, 1e6, 1e6, 0.61])
    assert full[0, 1] == 0.01 and full[5, 0] == 0.002


def test_wheel_twist_covariance_leaves_lateral_velocity_unknown():
    full = np.asarray(twist_covariance_6x6([[0.01, 0.002], [0.002, 0.03]])).reshape(6, 6)
    assert np.diag(full).tolist() == [0.01, 1e6, 1e6, 1e6, 1e6, 0.03]
    assert full[0, 5] == full[5, 0] == 0.002 and np.count_nonzero(full) == 8


def test_yaw_from_quaternion_round_trips_and_vectorizes():
    yaws = np.array([-3.0, -1.0, 0.0, 0.5, 2.9])
    np.testing.assert_allclose(yaw_from_quaternion(0.0, 0.0, np.sin(yaws / 2), np.cos(yaws / 2)), yaws)
    for yaw in yaws:
        assert abs(quaternion_to_yaw(yaw_to_quaternion(yaw)) - yaw) < 1e-12
    # a pure roll of pi has no yaw
    assert abs(quaternion_to_yaw(Quaternion(1.0, 0.0, 0.0, 0.0))) < 1e-12
