"""One tf lookup for the nodes: a planar pose, or None with the reason."""
import rospy
import tf2_ros

from project4.ros.conversions import transform_to_array


def lookup_pose(buffer, target, source, stamp, timeout):
    """((3,) pose (x, y, theta) of frame `source` in frame `target` at `stamp`, None) or (None, reason)."""
    try:
        t = buffer.lookup_transform(target, source, stamp, rospy.Duration(timeout))
    except tf2_ros.TransformException as e:   # base of Lookup/Connectivity/Extrapolation errors
        return None, str(e)
    return transform_to_array(t), None
