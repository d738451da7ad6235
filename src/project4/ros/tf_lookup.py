"""tf lookups for the nodes: a planar pose (and a sensor mount's orientation), a 3-D mount as a matrix, or
None with the reason."""
import rospy
import tf2_ros

from project4.ros.camera_conversions import transform_to_matrix
from project4.ros.conversions import is_upside_down, transform_to_array


def _lookup(buffer, target, source, stamp, timeout):
    """(TransformStamped, None) or (None, reason)."""
    try:
        return buffer.lookup_transform(target, source, stamp, rospy.Duration(timeout)), None
    except tf2_ros.TransformException as e:   # base of Lookup/Connectivity/Extrapolation errors
        return None, str(e)


def lookup_pose(buffer, target, source, stamp, timeout):
    """((3,) pose (x, y, theta) of frame `source` in frame `target` at `stamp`, None) or (None, reason)."""
    t, error = _lookup(buffer, target, source, stamp, timeout)
    return (None, error) if t is None else (transform_to_array(t), None)


def lookup_mount(buffer, target, source, timeout):
    """(pose (3,), upside_down, None) of sensor frame `source` in `target` (the latest tf), or (None, None,
    reason). upside_down: the sensor's z axis points down (conversions.is_upside_down)."""
    t, error = _lookup(buffer, target, source, rospy.Time(0), timeout)
    return (None, None, error) if t is None else (transform_to_array(t), is_upside_down(t), None)


def lookup_matrix(buffer, target, source, timeout, stamp=None):
    """(4x4 target <- source (the latest tf, or at `stamp`), None) or (None, reason): a 3-D mount such as a
    camera's."""
    t, error = _lookup(buffer, target, source, rospy.Time(0) if stamp is None else stamp, timeout)
    return (None, error) if t is None else (transform_to_matrix(t.transform), None)
