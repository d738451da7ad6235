"""Reader for planar laser logs in ROS 2 bags (sensor_msgs/LaserScan + nav_msgs/Odometry + tf_static).

Read with the pure-Python `rosbags` package (no ROS 2 installation needed). Bags without embedded message
definitions (like the TurtleBot4 bag of comprobo22/robot_localization) are decoded with the ROS 2 Humble
type store. Times are the messages' header stamps in float seconds (epoch); the odometry pose at each scan
is interpolated linearly between the two nearest odometry messages (heading along the shortest arc);
scans outside the odometry's time span are dropped. The laser's pose in the base frame is resolved from
/tf_static (chains of static transforms allowed) and reduced to the plane (x, y, yaw): the TurtleBot4's
RPLidar is mounted with a yaw of +90 degrees, which a replay must honour.
"""
import os
from pathlib import Path

import numpy as np

from project4.datasets.laser_log import LaserLog, LogFormatError
from project4.geometry import compose, wrap_angle, yaw_from_quaternion

DEFAULT_SCAN_TOPIC = '/scan'
DEFAULT_ODOM_TOPIC = '/odom'
DEFAULT_BASE_FRAME = 'base_link'


def _quaternion_yaw(q):
    return float(yaw_from_quaternion(q.x, q.y, q.z, q.w))


def _stamp(header):
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_HUMBLE)


def interpolate_poses(times, poses, query):
    """Poses (M, 3) at increasing `times` (M,) [s], linearly interpolated at `query` (K,) inside the span.

    x, y interpolate linearly; theta along the shortest arc between neighbours. Returns (K, 3).
    """
    times = np.asarray(times, dtype=np.float64)
    poses = np.asarray(poses, dtype=np.float64)
    query = np.asarray(query, dtype=np.float64)
    theta = np.unwrap(poses[:, 2])
    out = np.column_stack([np.interp(query, times, poses[:, 0]), np.interp(query, times, poses[:, 1]),
                           wrap_angle(np.interp(query, times, theta))])
    return out


def resolve_static_pose(static, parent, child):
    """Planar pose (3,) of frame `child` in frame `parent` from {child: (parent, (x, y, yaw))} static edges."""
    chain = []
    frame = child
    seen = set()
    while frame != parent:
        if frame not in static or frame in seen:
            raise LogFormatError(f'no static transform chain from {parent!r} to {child!r} in /tf_static')
        seen.add(frame)
        up, pose = static[frame]
        chain.append(pose)
        frame = up
    pose = np.zeros(3)
    for edge in reversed(chain):
        pose = compose(pose, edge)
    return pose


def read_rosbag2_laser_log(bag_path, scan_topic=DEFAULT_SCAN_TOPIC, odom_topic=DEFAULT_ODOM_TOPIC,
                           base_frame=DEFAULT_BASE_FRAME, t_end=None):
    """A ROS 2 bag's scans, odometry and static laser pose as a LaserLog.

    bag_path: the bag directory (with metadata.yaml) or its .db3 file's directory.
    t_end: stop reading after this many seconds of bag time (None: the whole bag).
    Raises LogFormatError for a missing bag/topic, a scan whose beam count or angles change, or a laser
    frame not linked to `base_frame` by /tf_static.
    """
    from rosbags.highlevel import AnyReader

    bag_path = Path(os.fspath(bag_path))
    if not bag_path.exists():
        raise LogFormatError(f'{bag_path}: bag not found')
    scan_times, scans, scan_frame, geometry = [], [], None, None
    odom_times, odom_poses = [], []
    static = {}
    try:
        reader_cm = AnyReader([bag_path], default_typestore=_typestore())
    except TypeError:  # rosbags without default_typestore
        reader_cm = AnyReader([bag_path])
    with reader_cm as reader:
        topics = {c.topic for c in reader.connections}
        for topic in (scan_topic, odom_topic):
            if topic not in topics:
                raise LogFormatError(f'{bag_path}: topic {topic} not in the bag (topics: {", ".join(sorted(topics))})')
        wanted = [c for c in reader.connections if c.topic in (scan_topic, odom_topic, '/tf_static')]
        stop = None if t_end is None else reader.start_time + int(t_end * 1e9)
        for conn, _, raw in reader.messages(connections=wanted, stop=stop):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == scan_topic:
                g = (float(msg.angle_min), float(msg.angle_increment), float(msg.range_min),
                     float(msg.range_max), len(msg.ranges))
                if geometry is None:
                    geometry, scan_frame = g, msg.header.frame_id
                elif g[4] != geometry[4] or not np.allclose(g[:2], geometry[:2]):
                    raise LogFormatError(f'{bag_path}: {scan_topic} message {len(scans)}: beam layout changed '
                                         f'from {geometry} to {g}')
                scan_times.append(_stamp(msg.header))
                scans.append(np.asarray(msg.ranges, dtype=np.float64))
            elif conn.topic == odom_topic:
                p = msg.pose.pose
                odom_times.append(_stamp(msg.header))
                odom_poses.append((p.position.x, p.position.y, _quaternion_yaw(p.orientation)))
            else:
                for tr in msg.transforms:
                    t = tr.transform
                    static[tr.child_frame_id] = (tr.header.frame_id, np.array(
                        [t.translation.x, t.translation.y, _quaternion_yaw(t.rotation)]))
    if not scans:
        raise LogFormatError(f'{bag_path}: no {scan_topic} messages')
    if len(odom_times) < 2:
        raise LogFormatError(f'{bag_path}: fewer than 2 {odom_topic} messages')
    odom_times = np.asarray(odom_times)
    odom_poses = np.asarray(odom_poses)
    order = np.argsort(odom_times, kind='stable')
    odom_times, odom_poses = odom_times[order], odom_poses[order]
    scan_times = np.asarray(scan_times)
    order = np.argsort(scan_times, kind='stable')
    scan_times = scan_times[order]
    ranges = np.vstack(scans)[order]
    inside = (scan_times >= odom_times[0]) & (scan_times <= odom_times[-1])
    laser_pose = (np.zeros(3) if scan_frame == base_frame
                  else resolve_static_pose(static, base_frame, scan_frame))
    angle_min, angle_increment, range_min, range_max, _ = geometry
    return LaserLog(scan_times[inside], interpolate_poses(odom_times, odom_poses, scan_times[inside]),
                    ranges[inside], angle_min, angle_increment, range_min, range_max, laser_pose,
                    name=bag_path.name)


def read_odometry(bag_path, odom_topic=DEFAULT_ODOM_TOPIC):
    """A bag's odometry messages (ROS 1 or 2): (times (M,) [s] in time order, poses (M, 3) [m, m, rad])."""
    from rosbags.highlevel import AnyReader

    bag_path = Path(os.fspath(bag_path))
    if not bag_path.exists():
        raise LogFormatError(f'{bag_path}: bag not found')
    times, poses = [], []
    with AnyReader([bag_path], default_typestore=_typestore()) as reader:
        wanted = [c for c in reader.connections if c.topic == odom_topic]
        if not wanted:
            raise LogFormatError(f'{bag_path}: topic {odom_topic} not in the bag')
        for conn, _, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            p = msg.pose.pose
            times.append(_stamp(msg.header))
            poses.append((p.position.x, p.position.y, _quaternion_yaw(p.orientation)))
    times, poses = np.asarray(times, dtype=float), np.asarray(poses, dtype=float).reshape(-1, 3)
    order = np.argsort(times, kind='stable')
    return times[order], poses[order]
