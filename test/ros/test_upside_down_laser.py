"""An upside-down laser (roll pi): its beams, mirrored into an upright scan, point where the 3-D mount says."""
import numpy as np
from geometry_msgs.msg import Quaternion, Transform

from project4.laser_scan import LaserScan
from project4.ros.conversions import is_upside_down, transform_to_array


def _quaternion(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (f(a / 2) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    return Quaternion(sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
                      cr * cp * cy + sr * sp * sy)


def _rotation(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_mirrored_beams_point_where_the_mount_sends_them():
    mount = Transform()
    mount.rotation = _quaternion(np.pi, 0.0, 0.7)
    assert is_upside_down(mount)
    yaw = transform_to_array(mount)[2]
    assert abs(yaw - 0.7) < 1e-12
    angle_min, inc, n = -2.0, 0.01, 401
    angles = angle_min + inc * np.arange(n)
    beams = _rotation(mount.rotation) @ np.stack([np.cos(angles), np.sin(angles), np.zeros(n)])   # (3, n)
    ranges = np.linspace(1.0, 5.0, n)
    up = LaserScan(ranges, angle_min, inc, 0.1, 10.0).upright()
    up_angles = yaw + up.angles                                     # as an upright laser at `yaw` sees them
    # beam k of the upright scan is beam n-1-k of the real one, in the same direction with the same range
    np.testing.assert_allclose(np.cos(up_angles), beams[0][::-1], atol=1e-12)
    np.testing.assert_allclose(np.sin(up_angles), beams[1][::-1], atol=1e-12)
    np.testing.assert_array_equal(up.ranges, ranges[::-1])
    uneven = LaserScan.from_angles(ranges, angles + 1e-3 * np.sin(angles), 0.1, 10.0).upright()
    assert not uneven.evenly_spaced
    np.testing.assert_allclose(uneven.angles, -(angles + 1e-3 * np.sin(angles))[::-1], atol=1e-12)


def test_upright_and_tilted_mounts_are_not_upside_down():
    for roll, pitch in ((0.0, 0.0), (0.3, 0.0), (0.0, -0.4), (np.pi / 2 - 0.1, 0.0)):
        mount = Transform()
        mount.rotation = _quaternion(roll, pitch, 1.0)
        assert not is_upside_down(mount)
