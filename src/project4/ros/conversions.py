"""Conversions between ROS messages and the library's numpy types (poses (x, y, theta), OccupancyMap, scans)."""
import math

import numpy as np
from geometry_msgs.msg import Pose, Quaternion, TransformStamped
from nav_msgs.msg import MapMetaData, OccupancyGrid

from project4.laser_scan import LaserScan
from project4.maps import OccupancyMap


def yaw_to_quaternion(yaw):
    """Planar rotation yaw [rad] -> geometry_msgs/Quaternion."""
    return Quaternion(0.0, 0.0, float(np.sin(yaw / 2.0)), float(np.cos(yaw / 2.0)))


def quaternion_to_yaw(q):
    """geometry_msgs/Quaternion -> yaw [rad] (rotation about z): geometry.yaw_from_quaternion on floats."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose_to_array(pose):
    """geometry_msgs/Pose -> (x, y, theta)."""
    return np.array([pose.position.x, pose.position.y, quaternion_to_yaw(pose.orientation)])


def array_to_pose(xyt):
    """(x, y, theta) -> geometry_msgs/Pose (z = 0)."""
    p = Pose()
    p.position.x, p.position.y = float(xyt[0]), float(xyt[1])
    p.orientation = yaw_to_quaternion(xyt[2])
    return p


def is_upside_down(transform):
    """Whether the child frame of a geometry_msgs/Transform (or TransformStamped) has its z axis pointing down
    in the parent: a laser mounted so (a roll of pi) sweeps its beams the other way round in the parent."""
    q = getattr(transform, 'transform', transform).rotation
    return 1.0 - 2.0 * (q.x * q.x + q.y * q.y) < 0.0


def transform_to_array(transform):
    """geometry_msgs/Transform (or TransformStamped) -> (x, y, theta)."""
    t = getattr(transform, 'transform', transform)
    return np.array([t.translation.x, t.translation.y, quaternion_to_yaw(t.rotation)])


def array_to_transform(xyt, parent, child, stamp):
    """(x, y, theta) of `child` in `parent` -> geometry_msgs/TransformStamped."""
    msg = TransformStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    msg.transform.translation.x, msg.transform.translation.y = float(xyt[0]), float(xyt[1])
    msg.transform.rotation = yaw_to_quaternion(xyt[2])
    return msg


def covariance_3x3_to_6x6(cov, unobserved=0.0):
    """(x, y, theta) covariance (3, 3) -> the 36-element row-major list of a ROS pose covariance.

    Also packs a planar twist covariance (vx, vy, wz). unobserved: the z, roll, pitch variances
    (e.g. 1e6 for "not estimated"); their other entries stay 0.
    """
    out = np.zeros(36)
    out[_UNOBSERVED_FLAT] = unobserved
    out[_PLANAR_FLAT] = np.asarray(cov, dtype=float).reshape(9)
    return out.tolist()


# the (x, y, yaw) rows and columns (0, 1, 5) of a row-major 6x6 covariance; the diagonal of z, roll, pitch
_PLANAR_FLAT = np.array([6 * i + j for i in (0, 1, 5) for j in (0, 1, 5)])
_UNOBSERVED_FLAT = np.array([14, 21, 28])


def covariance_6x6_to_3x3(cov36):
    """A ROS pose covariance (36 values) -> the (x, y, theta) block (3, 3)."""
    full = np.asarray(cov36, dtype=float).reshape(6, 6)
    idx = np.array([0, 1, 5])
    return full[np.ix_(idx, idx)]


def scan_from_msg(msg):
    """sensor_msgs/LaserScan -> project4.laser_scan.LaserScan (ranges as float64, stamp [s]).

    Raises ValueError for non-finite angles."""
    return LaserScan(np.asarray(msg.ranges, dtype=np.float64), float(msg.angle_min), float(msg.angle_increment),
                     float(msg.range_min), float(msg.range_max), msg.header.stamp.to_sec())


def map_metadata(occupancy_map, stamp=None):
    """nav_msgs/MapMetaData of an OccupancyMap."""
    info = MapMetaData()
    if stamp is not None:
        info.map_load_time = stamp
    info.resolution = occupancy_map.resolution
    info.width, info.height = occupancy_map.width, occupancy_map.height
    info.origin = array_to_pose(occupancy_map.origin)
    return info


def occupancy_map_to_msg(occupancy_map, frame_id='map', stamp=None):
    """OccupancyMap -> nav_msgs/OccupancyGrid (same row order: row 0 at the map's bottom)."""
    msg = OccupancyGrid()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info = map_metadata(occupancy_map, stamp)
    msg.data = occupancy_map.data.ravel().tolist()
    return msg


def msg_to_occupancy_map(msg):
    """nav_msgs/OccupancyGrid -> OccupancyMap; raises ValueError if the data size does not match."""
    w, h = msg.info.width, msg.info.height
    data = np.asarray(msg.data, dtype=np.int8)
    if data.size != w * h or data.size == 0:
        raise ValueError(f'OccupancyGrid has {data.size} cells, expected width*height = {w}*{h}')
    return OccupancyMap(data.reshape(h, w), msg.info.resolution, tuple(pose_to_array(msg.info.origin)))
