"""read_sim_drive: scans and ground truth of a simulated drive from a ROS 1 bag (no ROS master needed)."""
import numpy as np
import pytest
import rosbag
import rospy
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from project4.ros.conversions import yaw_to_quaternion
from project4.ros.sim_bag import read_sim_drive


def truth(t, x, y, yaw):
    msg = Odometry()
    msg.header.stamp = rospy.Time.from_sec(t)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation = yaw_to_quaternion(yaw)
    return msg


def scan(t, value):
    msg = LaserScan()
    msg.header.stamp = rospy.Time.from_sec(t)
    msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max = -1.0, 0.5, 0.1, 10.0
    msg.ranges = [value] * 5
    return msg


def write_drive(path, scans=True, odom=False):
    """The car drives north along x = 1.02 at 1 m/s from y = 0 (t = 0) to y = 10 (t = 10), then back south
    along x = 1. Its odometry (odom frame: x along the first heading) reads 2 % short."""
    with rosbag.Bag(str(path), 'w') as bag:
        for k in range(21):                       # ground truth at 1 Hz
            t = float(k)
            x, y = (1.02, t) if t <= 10 else (1.0, 20.0 - t)
            yaw = np.pi / 2 if t < 10 else -np.pi / 2
            bag.write('/ground_truth/odom', truth(t, x, y, yaw), rospy.Time.from_sec(t))
            if odom:
                bag.write('/odom', truth(t, 0.98 * y, 0.0, yaw - np.pi / 2), rospy.Time.from_sec(t))
        if scans:
            for k in range(80):                   # scans at 4 Hz, ranges = their stamp
                t = 0.25 * k
                bag.write('/scan', scan(t, t), rospy.Time.from_sec(t))


def test_the_drive_starts_at_the_first_pass_and_ends_after_the_travel(tmp_path):
    write_drive(tmp_path / 'd.bag')
    drive = read_sim_drive(str(tmp_path / 'd.bag'), (1.0, 3.0), 2.0)
    # the car passes (1, 3) 2 cm off at t = 3 and right over it at t = 17: the first pass counts
    assert drive.stamps[0] == pytest.approx(3.0)
    assert drive.stamps[-1] == pytest.approx(5.0)            # 2 m at 1 m/s
    np.testing.assert_allclose(drive.path[:, 1], drive.stamps, atol=1e-9)   # interpolated at the scans
    np.testing.assert_allclose(drive.path[:, 0], 1.02)
    np.testing.assert_allclose(drive.path[:, 2], np.pi / 2, atol=1e-9)
    ranges, a0, inc, rmin, rmax = drive.scans[0]
    np.testing.assert_allclose(ranges, 3.0)
    assert (a0, inc, rmin, rmax) == (-1.0, 0.5, pytest.approx(0.1), 10.0)
    assert drive.odom is None


def test_the_odometry_is_read_at_the_scan_stamps(tmp_path):
    write_drive(tmp_path / 'd.bag', odom=True)
    drive = read_sim_drive(str(tmp_path / 'd.bag'), (1.0, 3.0), 2.0)
    np.testing.assert_allclose(drive.odom[:, 0], 0.98 * drive.stamps, atol=1e-9)
    np.testing.assert_allclose(drive.odom[:, 1:], 0.0, atol=1e-9)


def test_a_heading_across_pi_is_interpolated_the_short_way(tmp_path):
    """Heading west, the yaw of the ground truth alternates 3.1 / -3.1 rad (across +-pi)."""
    with rosbag.Bag(str(tmp_path / 'w.bag'), 'w') as bag:
        for k in range(5):
            t = float(k)
            bag.write('/ground_truth/odom', truth(t, -t, 0.0, 3.1 if k % 2 == 0 else -3.1), rospy.Time.from_sec(t))
        for k in range(16):
            bag.write('/scan', scan(0.25 * k, 1.0), rospy.Time.from_sec(0.25 * k))
    drive = read_sim_drive(str(tmp_path / 'w.bag'), (0.0, 0.0), 3.0)
    assert len(drive.stamps) == 13                            # t = 0 ... 3 s
    assert np.all(np.abs(drive.path[:, 2]) > 3.09)           # near pi, never through 0
    assert abs(drive.path[2, 2]) == pytest.approx(np.pi, abs=1e-9)   # t = 0.5: half way from 3.1 to -3.1


def test_the_drive_ends_where_the_car_was_teleported(tmp_path):
    """Ground truth at 10 Hz along y = 0 at 1 m/s, teleported 5 m ahead at t = 4 (the kidnap)."""
    with rosbag.Bag(str(tmp_path / 'k.bag'), 'w') as bag:
        for k in range(81):
            t = 0.1 * k
            bag.write('/ground_truth/odom', truth(t, t + (5.0 if t > 4.05 else 0.0), 0.0, 0.0), rospy.Time.from_sec(t))
        for k in range(33):
            bag.write('/scan', scan(0.25 * k, 1.0), rospy.Time.from_sec(0.25 * k))
    drive = read_sim_drive(str(tmp_path / 'k.bag'), (0.0, 0.0), 20.0)
    assert drive.stamps[-1] == pytest.approx(4.0)             # the last scan before the jump
    assert np.all(np.diff(drive.path[:, 0]) < 0.3)


def test_a_bag_without_scans_or_a_place_never_passed_is_a_clear_error(tmp_path):
    write_drive(tmp_path / 'noscan.bag', scans=False)
    with pytest.raises(ValueError, match='/scan'):
        read_sim_drive(str(tmp_path / 'noscan.bag'), (1.0, 3.0), 2.0)
    write_drive(tmp_path / 'd.bag')
    with pytest.raises(ValueError, match='never passes'):
        read_sim_drive(str(tmp_path / 'd.bag'), (5.0, 3.0), 2.0)
