"""One tf lookup for the nodes: a planar pose, or None with the reason."""
import rospy
import tf2_ros

from project4.ros.conversions import is_upside_down, transform_to_array


def lookup_mount(buffer, target, source, timeout):
    """(pose (3,), upside_down, None) of sensor frame `source` in `target` (the latest tf), or (None, None,
    reason). upside_down: the sensor's z axis points down (conversions.is_upside_down)."""
    try:
        t = buffer.lookup_transform(target, source, rospy.Time(0), rospy.Duration(timeout))
    except tf2_ros.TransformException as e:
        return None, None, str(e)
    return transform_to_array(t), is_upside_down(t), None


def lookup_pose(buffer, target, source, stamp, timeout):
    """((3,) pose (x, y, theta) of frame `source` in frame `target` at `stamp`, None) or (None, reason)."""
    try:
        t = buffer.lookup_transform(target, source, stamp, rospy.Duration(timeout))
    except tf2_ros.TransformException as e:   # base of Lookup/Connectivity/Extrapolation errors
        return None, str(e)
    return transform_to_array(t), None
