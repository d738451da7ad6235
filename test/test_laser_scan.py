"""LaserScan: the one scan type of AMCL, the scan matcher and SLAM."""
import numpy as np
import pytest

from project4.laser_scan import LaserScan
from project4.localization import select_beams
from project4.scan_matching.correspondences import scan_points


def test_even_bearings_become_angle_min_and_increment():
    angles = -1.0 + 0.01 * np.arange(201)
    scan = LaserScan.from_angles(np.ones(201), angles, 0.1, 10.0, 3.5)
    assert scan.evenly_spaced and scan.angle_min == pytest.approx(-1.0) and scan.angle_increment == pytest.approx(0.01)
    np.testing.assert_allclose(scan.angles, angles, atol=1e-12)
    assert scan.angle_max == pytest.approx(1.0) and scan.stamp == 3.5 and len(scan) == 201


def test_uneven_bearings_are_kept_and_used_by_every_consumer():
    angles = np.array([-0.5, -0.2, 0.0, 0.4, 0.45])
    ranges = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    scan = LaserScan.from_angles(ranges, angles, 0.1, 10.0)
    assert not scan.evenly_spaced
    np.testing.assert_array_equal(scan.angles, angles)
    beams = select_beams(scan, 5)
    np.testing.assert_array_equal(beams.bearings, angles)
    points, idx = scan_points(scan)
    np.testing.assert_allclose(points, np.column_stack([ranges * np.cos(angles), ranges * np.sin(angles)]))


def test_upright_twice_is_the_same_scan():
    scan = LaserScan(np.linspace(1.0, 2.0, 11), -0.3, 0.06, 0.1, 5.0, 2.0)
    up = scan.upright()
    np.testing.assert_array_equal(up.ranges, scan.ranges[::-1])
    np.testing.assert_allclose(up.angles, -scan.angles[::-1], atol=1e-12)
    back = up.upright()
    np.testing.assert_allclose(back.angles, scan.angles, atol=1e-12)
    np.testing.assert_array_equal(back.ranges, scan.ranges)
    assert back.stamp == 2.0


def test_bad_scans_are_refused_with_the_reason():
    with pytest.raises(ValueError, match='1-D'):
        LaserScan(np.ones((3, 2)), 0.0, 0.1)
    with pytest.raises(ValueError, match='not finite'):
        LaserScan(np.ones(3), np.nan, 0.1)
    with pytest.raises(ValueError, match='3 ranges but 2 angles'):
        LaserScan.from_angles(np.ones(3), [0.0, 0.1])
    with pytest.raises(ValueError, match='differ in shape'):
        LaserScan(np.ones(3), 0.0, 0.1, bearings=np.zeros(2))


def test_a_log_scan_carries_its_readings_geometry_and_stamp():
    class Log:
        times = np.array([0.0, 0.1])
        ranges = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
        angles = np.array([-0.1, 0.0, 0.1])
        range_min, range_max = 0.05, 30.0
    log = Log()
    scan = LaserScan.of_log(log, 1)
    np.testing.assert_array_equal(scan.ranges, [4.0, 5.0, 6.0])
    assert scan.stamp == 0.1 and scan.range_max == 30.0 and scan.evenly_spaced
    with_other = scan.with_ranges([7.0, 8.0, 9.0]).stamped(0.2)
    assert with_other.stamp == 0.2 and with_other.angle_min == scan.angle_min
