"""The array fast paths of project4.ros.fast_messages give exactly what rospy / genpy give for the same message."""
import io

import genpy
import numpy as np
import pytest
import rospy
from geometry_msgs.msg import PoseArray, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry, Path
from rospy.msg import serialize_message
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from project4.maps import OccupancyMap
from project4.ros.conversions import (array_to_pose, array_to_transform, covariance_3x3_to_6x6, covariance_6x6_to_3x3,
                                      occupancy_map_to_msg, pose_to_array)
from project4.ros.fast_messages import (GridMessage, LazyTFMessage, NumpyLaserScan, ParticleCloud, PlanarOdometry,
                                        PlanarPath, PlanarPoseWithCovariance, PlanarTransforms, poses_wire_bytes)
from project4.testing import seeded_rng


def _wire(msg, seq=17):
    """The bytes rospy writes on a connection for msg (length prefix, header seq filled in)."""
    b = io.BytesIO()
    serialize_message(b, seq, msg)
    return b.getvalue()


def _particles(n, seed):
    rng = seeded_rng(seed)
    p = np.column_stack([rng.uniform(-20, 20, n), rng.uniform(-20, 20, n), rng.uniform(-np.pi, np.pi, n)])
    if n >= 4:
        p[:4, 2] = [np.pi, -np.pi, 0.0, -0.0]        # quaternion signs at the wrap
    return p


@pytest.mark.parametrize('n', [0, 1, 7, 500, 2000])
def test_particle_cloud_bytes_equal_rospys_pose_array(n):
    particles = _particles(n, 1 + n)
    stamp = rospy.Time(1234, 567890123)
    slow = PoseArray()
    slow.header.frame_id, slow.header.stamp = 'map', stamp
    slow.poses = [array_to_pose(p) for p in particles]
    fast = ParticleCloud(particles, 'map', stamp)
    assert _wire(fast) == _wire(slow)
    # and it reads back as the same PoseArray
    back = PoseArray()
    back.deserialize(_wire(fast)[4:])
    assert back.header.seq == 17 and back.header.stamp == stamp and len(back.poses) == n
    assert [(q.position.x, q.orientation.z, q.orientation.w) for q in back.poses] == \
        [(q.position.x, q.orientation.z, q.orientation.w) for q in slow.poses]


def test_particle_cloud_copies_its_particles_and_takes_a_unicode_frame():
    particles = _particles(5, 2)
    fast = ParticleCloud(particles, 'kart\u00e9', rospy.Time(3, 4))
    particles[:] = 0.0
    slow = PoseArray()
    slow.header.frame_id, slow.header.stamp = 'kart\u00e9', rospy.Time(3, 4)
    slow.poses = [array_to_pose(p) for p in _particles(5, 2)]
    assert _wire(fast, 0) == _wire(slow, 0)
    assert len(poses_wire_bytes(np.zeros((3, 3)))) == 3 * 7 * 8


def _scan(ranges, intensities=()):
    msg = LaserScan()
    msg.header.stamp, msg.header.frame_id = rospy.Time(12, 345), 'laser'
    msg.angle_min, msg.angle_max, msg.angle_increment = -2.356194, 2.356194, 4.712389 / 1080
    msg.time_increment, msg.scan_time, msg.range_min, msg.range_max = 0.0, 0.025, 0.02, 30.0
    msg.ranges, msg.intensities = list(ranges), list(intensities)
    return msg


@pytest.mark.parametrize('n', [0, 1, 1081, 4000])
def test_numpy_laser_scan_reads_the_same_arrays_as_genpy(n):
    rng = seeded_rng(100 + n)
    ranges = rng.uniform(0.0, 30.0, n).astype(np.float32)
    if n >= 4:
        ranges[[0, 1, 2, 3]] = [np.nan, np.inf, -np.inf, 0.0]
    intensities = rng.uniform(0.0, 1e4, n if n % 2 else 0).astype(np.float32)
    data = _wire(_scan(ranges.tolist(), intensities.tolist()))[4:]
    slow, fast = LaserScan(), NumpyLaserScan()
    slow.deserialize(data)
    fast.deserialize(data)
    assert isinstance(fast.ranges, np.ndarray) and fast.ranges.dtype == np.float32
    np.testing.assert_array_equal(fast.ranges.astype(np.float64), np.asarray(slow.ranges, dtype=np.float64))
    np.testing.assert_array_equal(fast.intensities, np.asarray(slow.intensities, dtype=np.float32))
    for field in ('angle_min', 'angle_max', 'angle_increment', 'time_increment', 'scan_time', 'range_min',
                  'range_max'):
        assert getattr(fast, field) == getattr(slow, field)
    assert (fast.header.stamp, fast.header.frame_id) == (slow.header.stamp, slow.header.frame_id)
    if n >= 4:
        assert np.isnan(fast.ranges[0]) and fast.ranges[1] == np.inf and fast.ranges[2] == -np.inf
    assert NumpyLaserScan._md5sum == LaserScan._md5sum and NumpyLaserScan._type == LaserScan._type


def _planar_cov(rng):
    a = rng.normal(size=(3, 3))
    return a @ a.T


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_planar_pose_with_covariance_bytes_equal_rospys(seed):
    rng = seeded_rng(200 + seed)
    pose = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-np.pi, np.pi)])
    if seed == 0:
        pose[2] = np.pi                      # the quaternion's sign at the wrap
    cov = _planar_cov(rng)
    stamp = rospy.Time(99, 123456789)
    slow = PoseWithCovarianceStamped()
    slow.header.stamp, slow.header.frame_id = stamp, 'map'
    slow.pose.pose = array_to_pose(pose)
    slow.pose.covariance = covariance_3x3_to_6x6(cov)
    fast = PlanarPoseWithCovariance(pose, cov, 'map', stamp)
    assert _wire(fast, 5) == _wire(slow, 5)
    back = PoseWithCovarianceStamped()
    back.deserialize(_wire(fast, 5)[4:])
    np.testing.assert_array_equal(covariance_6x6_to_3x3(back.pose.covariance), cov)
    np.testing.assert_allclose(pose_to_array(back.pose.pose), pose, atol=1e-12)


def test_planar_transforms_bytes_equal_rospys():
    rng = seeded_rng(300)
    items = [(np.array([rng.uniform(-9, 9), rng.uniform(-9, 9), rng.uniform(-np.pi, np.pi)]), parent, child,
              rospy.Time(7, 800 + k)) for k, (parent, child) in enumerate([('map', 'odom'), ('odom', 'base_link'),
                                                                           ('base_link', 'laser\u00e9')])]
    for n in (0, 1, 3):
        slow = TFMessage([array_to_transform(*item) for item in items[:n]])
        assert _wire(PlanarTransforms(items[:n])) == _wire(slow)


def test_lazy_tf_message_reads_what_genpy_reads_and_only_when_asked():
    msg = TFMessage([array_to_transform(np.array([1.0, -2.0, 0.5]), 'odom', 'base_link', rospy.Time(3, 4)),
                     array_to_transform(np.array([0.2, 0.0, 0.0]), 'base_link', 'laser', rospy.Time(3, 5))])
    data = _wire(msg)[4:]
    lazy = LazyTFMessage().deserialize(data)
    assert lazy.transforms == []               # not parsed yet
    assert lazy.unpack() is lazy
    slow = TFMessage()
    slow.deserialize(data)
    assert lazy.transforms == slow.transforms and len(lazy.transforms) == 2
    assert lazy.unpack().transforms == slow.transforms     # once
    with pytest.raises(genpy.DeserializationError):
        LazyTFMessage().deserialize(data[:30]).unpack()
    assert LazyTFMessage._md5sum == TFMessage._md5sum and LazyTFMessage._type == TFMessage._type


def test_grid_message_bytes_equal_rospys_occupancy_grid():
    rng = seeded_rng(400)
    occ = OccupancyMap(rng.choice(np.array([-1, 0, 100, 37], dtype=np.int8), size=(23, 41)), 0.05, (-3.0, 2.5, 0.0))
    slow = occupancy_map_to_msg(occ, 'map', rospy.Time(11, 12))
    fast = GridMessage(slow.header, slow.info, occ.data)
    assert _wire(fast, 3) == _wire(slow, 3)
    assert fast.data == slow.data


@pytest.mark.parametrize('n', [0, 1, 300])
def test_planar_path_bytes_equal_rospys_path(n):
    rng = seeded_rng(500 + n)
    stamps = np.sort(rng.uniform(0.0, 2e5, n))
    if n:
        stamps[0] = 12.999999999            # a stamp just below a whole second
    poses = np.column_stack([rng.uniform(-30, 30, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    slow = Path()
    slow.header.frame_id, slow.header.stamp = 'map', rospy.Time(100, 5)
    for t, p in zip(stamps, poses):
        ps = PoseStamped()
        ps.header.frame_id, ps.header.stamp = 'map', rospy.Time.from_sec(t)
        ps.pose = array_to_pose(p)
        slow.poses.append(ps)
    assert _wire(PlanarPath('map', rospy.Time(100, 5), stamps, poses), 9) == _wire(slow, 9)


def test_planar_odometry_bytes_equal_rospys_odometry():
    rng = seeded_rng(600)
    pose, twist = rng.normal(size=3), rng.normal(size=3)
    pose_cov, twist_cov = covariance_3x3_to_6x6(_planar_cov(rng), 1e6), covariance_3x3_to_6x6(_planar_cov(rng), 1e6)
    stamp = rospy.Time(41, 999)
    slow = Odometry()
    slow.header.stamp, slow.header.frame_id, slow.child_frame_id = stamp, 'odom', 'base_link'
    slow.pose.pose, slow.pose.covariance = array_to_pose(pose), pose_cov
    slow.twist.twist.linear.x, slow.twist.twist.linear.y = float(twist[0]), float(twist[1])
    slow.twist.twist.angular.z = float(twist[2])
    slow.twist.covariance = twist_cov
    fast = PlanarOdometry('odom', 'base_link', stamp, pose, pose_cov, twist, twist_cov)
    assert _wire(fast, 2) == _wire(slow, 2)


def test_numpy_laser_scan_reads_what_numpy_msg_reads_and_refuses_short_bytes():
    from rospy.numpy_msg import numpy_msg
    rng = seeded_rng(120)
    msg = _scan(rng.uniform(0.0, 30.0, 1081).astype(np.float32).tolist(), [1.0, 2.0])
    msg.header.seq, msg.header.frame_id = 99, 'car1/läser'
    data = _wire(msg)[4:]
    theirs, ours = numpy_msg(LaserScan)().deserialize(data), NumpyLaserScan().deserialize(data)
    assert (ours.header.seq, ours.header.stamp, ours.header.frame_id) == (
        theirs.header.seq, theirs.header.stamp, theirs.header.frame_id)
    assert type(ours.header.stamp) is type(theirs.header.stamp)
    np.testing.assert_array_equal(ours.ranges, theirs.ranges)
    np.testing.assert_array_equal(ours.intensities, theirs.intensities)
    assert ours.ranges.dtype == theirs.ranges.dtype
    for cut in (10, 60, len(data) - 1):
        with pytest.raises(genpy.DeserializationError):
            NumpyLaserScan().deserialize(data[:cut])


@pytest.mark.parametrize('n', [0, 1, 5, 300])
def test_weight_array_bytes_equal_rospys_float32_multi_array(n):
    from std_msgs.msg import Float32MultiArray
    from project4.ros.fast_messages import WeightArray
    values = seeded_rng(130 + n).dirichlet(np.ones(max(n, 1)))[:n]
    assert _wire(WeightArray(values)) == _wire(Float32MultiArray(data=[float(v) for v in values]))
