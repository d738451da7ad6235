"""The ROS 2 bag reader: a synthetic bag built with rosbags (known answers), then the real TurtleBot4 bag."""
import os

import numpy as np
import pytest

from project4.datasets.laser_log import LogFormatError
from project4.datasets.rosbag2_scans import interpolate_poses, read_rosbag2_laser_log
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs',
                    'turtlebot4_mac')
BAG = os.path.join(DATA, 'macfirst_floor_take_2')
needs_data = pytest.mark.skipif(not os.path.isdir(BAG), reason=missing_reason(BAG))


def _write_bag(path, scan_stamps, odom, statics, scan_frame='laser', beams=8, reverse_scans=False):
    """A bag with /scan (beams ranges 1..beams m), /odom [(t, x, y, yaw)], /tf_static [(parent, child, x, y, yaw)]."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore
    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header']

    def header(t, frame):
        return Header(stamp=Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9))), frame_id=frame)

    def quat(yaw):
        return T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=np.sin(yaw / 2), w=np.cos(yaw / 2))

    vec3 = T['geometry_msgs/msg/Vector3']
    with Writer(path, version=8) as w:
        c_scan = w.add_connection('/scan', 'sensor_msgs/msg/LaserScan', typestore=ts)
        c_odom = w.add_connection('/odom', 'nav_msgs/msg/Odometry', typestore=ts)
        c_tf = w.add_connection('/tf_static', 'tf2_msgs/msg/TFMessage', typestore=ts)
        transforms = [T['geometry_msgs/msg/TransformStamped'](
            header=header(100.0, parent), child_frame_id=child,
            transform=T['geometry_msgs/msg/Transform'](translation=vec3(x=x, y=y, z=0.1), rotation=quat(yaw)))
            for parent, child, x, y, yaw in statics]
        msg = T['tf2_msgs/msg/TFMessage'](transforms=transforms)
        w.write(c_tf, int(100e9), ts.serialize_cdr(msg, 'tf2_msgs/msg/TFMessage'))
        events = [(t, 'odom', (x, y, a)) for t, x, y, a in odom] + [(t, 'scan', None) for t in scan_stamps]
        events.sort(key=lambda e: e[0])
        if reverse_scans:  # scans written out of stamp order
            events = [e for e in events if e[1] == 'odom'] + [e for e in events if e[1] == 'scan'][::-1]
        for t, kind, value in events:
            if kind == 'odom':
                pose = T['geometry_msgs/msg/Pose'](position=T['geometry_msgs/msg/Point'](x=value[0], y=value[1], z=0.0),
                                                   orientation=quat(value[2]))
                m = T['nav_msgs/msg/Odometry'](
                    header=header(t, 'odom'), child_frame_id='base_link',
                    pose=T['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=np.zeros(36)),
                    twist=T['geometry_msgs/msg/TwistWithCovariance'](
                        twist=T['geometry_msgs/msg/Twist'](linear=vec3(x=0.0, y=0.0, z=0.0),
                                                           angular=vec3(x=0.0, y=0.0, z=0.0)),
                        covariance=np.zeros(36)))
                w.write(c_odom, int(t * 1e9), ts.serialize_cdr(m, 'nav_msgs/msg/Odometry'))
            else:
                m = T['sensor_msgs/msg/LaserScan'](
                    header=header(t, scan_frame), angle_min=-1.0, angle_max=-1.0 + 0.25 * (beams - 1),
                    angle_increment=0.25, time_increment=0.0, scan_time=0.1, range_min=0.1, range_max=10.0,
                    ranges=np.arange(1, beams + 1, dtype=np.float32), intensities=np.zeros(0, np.float32))
                w.write(c_scan, int(t * 1e9), ts.serialize_cdr(m, 'sensor_msgs/msg/LaserScan'))


def test_interpolate_poses_shortest_arc():
    times = np.array([0.0, 1.0])
    poses = np.array([[0.0, 0.0, 3.0], [2.0, -2.0, -3.0]])  # heading crosses +-pi
    out = interpolate_poses(times, poses, [0.5])
    np.testing.assert_allclose(out[0, :2], [1.0, -1.0])
    assert abs(abs(out[0, 2]) - np.pi) < 1e-9


def test_synthetic_bag(tmp_path):
    bag = tmp_path / 'bag'
    odom = [(100.0 + 0.1 * k, 0.1 * k, 0.0, 0.05 * k) for k in range(11)]  # 1 m/s, 0.5 rad/s for 1 s
    scans = [100.05, 100.55, 100.95, 101.5]  # the last lies after the odometry: dropped
    statics = [('base_link', 'mount', 0.1, 0.0, 0.0), ('mount', 'laser', 0.0, 0.05, np.pi / 2)]
    _write_bag(bag, scans, odom, statics, beams=8, reverse_scans=True)
    log = read_rosbag2_laser_log(bag)
    assert len(log) == 3 and log.beam_count == 8
    np.testing.assert_allclose(log.times, scans[:3], atol=1e-6)
    np.testing.assert_allclose(log.odom_poses[1], [0.55, 0.0, 0.275], atol=1e-6)
    np.testing.assert_allclose(log.laser_pose, [0.1, 0.05, np.pi / 2], atol=1e-6)
    np.testing.assert_allclose(log.ranges[0], np.arange(1, 9))
    np.testing.assert_allclose(log.angles[[0, 7]], [-1.0, 0.75])
    assert (log.range_min, log.range_max) == (pytest.approx(0.1), pytest.approx(10.0))
    short = read_rosbag2_laser_log(bag, t_end=0.65)  # odometry up to 100.6 s
    assert len(short) == 2


def test_missing_static_transform_and_topic(tmp_path):
    bag = tmp_path / 'bag'
    _write_bag(bag, [100.05], [(100.0, 0, 0, 0), (100.1, 0, 0, 0)], [('base_link', 'other', 0, 0, 0)])
    with pytest.raises(LogFormatError, match="no static transform chain from 'base_link' to 'laser'"):
        read_rosbag2_laser_log(bag)
    with pytest.raises(LogFormatError, match='topic /scan_front not in the bag'):
        read_rosbag2_laser_log(bag, scan_topic='/scan_front')
    with pytest.raises(LogFormatError, match='bag not found'):
        read_rosbag2_laser_log(tmp_path / 'nothing')


@needs_data
def test_real_turtlebot4_bag():
    log = read_rosbag2_laser_log(BAG)
    # 357 scans in the bag; 3 fall outside the odometry's time span
    assert len(log) == 354 and log.beam_count == 720
    assert log.duration == pytest.approx(45.76, abs=0.05)
    assert np.all(np.diff(log.times) > 0) and 1.66e9 < log.times[0] < 1.67e9  # header stamps, epoch seconds
    # RPLidar 13.95 cm above, 3.9 mm ahead of base_link, turned +90 degrees (TurtleBot4 URDF)
    np.testing.assert_allclose(log.laser_pose, [0.00393584, 0.0, np.pi / 2], atol=1e-6)
    assert log.range_max == pytest.approx(12.0) and log.range_min == pytest.approx(0.15)
    assert log.angles[-1] == pytest.approx(np.pi, abs=1e-3)
    # odometry in metres: the first pose and a plausible path length for 46 s of driving
    np.testing.assert_allclose(log.odom_poses[0, :2], [6.5396, -8.8584], atol=1e-3)
    assert 5.0 < log.travelled()[-1] < 15.0
