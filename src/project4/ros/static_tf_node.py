"""static_transform_publisher: tf2_ros's executable of that name, in Python (latched /tf_static).

Usage (as tf2_ros): static_transform_publisher x y z yaw pitch roll frame_id child_frame_id
               or: static_transform_publisher x y z qx qy qz qw frame_id child_frame_id
Translation [m], angles [rad] (rotation = Rz(yaw) Ry(pitch) Rx(roll)); the transform gives child_frame_id's
pose in frame_id.
"""
import math
import sys

import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped

from project4.ros.interface import NodeInterface, Transform
from project4.ros.params import warn_unknown_parameters

USAGE = ('usage: static_transform_publisher x y z yaw pitch roll frame_id child_frame_id\n'
         '   or: static_transform_publisher x y z qx qy qz qw frame_id child_frame_id')


INTERFACE = NodeInterface(
    executable='static_transform_publisher',
    summary="tf2_ros's static_transform_publisher, in Python: one latched transform on /tf_static.",
    usage='rosrun project4 static_transform_publisher x y z yaw pitch roll frame_id child_frame_id\n'
          'rosrun project4 static_transform_publisher x y z qx qy qz qw frame_id child_frame_id',
    tf_broadcasts=(Transform('frame_id', 'child_frame_id', "the command line's transform: translation [m], "
                             'rotation Rz(yaw) Ry(pitch) Rx(roll) [rad] or a quaternion', static=True),),
)


def ypr_to_quaternion(yaw, pitch, roll):
    """(x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll)."""
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def parse_args(argv):
    """Command-line words (ROS remappings removed) -> TransformStamped (stamp unset); ValueError if bad."""
    if len(argv) not in (8, 9):
        raise ValueError(f'expected 8 or 9 arguments, got {len(argv)}')
    try:
        numbers = [float(v) for v in argv[:-2]]
    except ValueError:
        raise ValueError(f'the first {len(argv) - 2} arguments must be numbers, got {argv[:-2]}') from None
    if not all(math.isfinite(v) for v in numbers):
        raise ValueError(f'arguments must be finite, got {numbers}')
    parent, child = argv[-2], argv[-1]
    if not parent or not child or parent == child:
        raise ValueError(f'frame_id and child_frame_id must be two different names, got {parent!r}, {child!r}')
    if len(numbers) == 6:
        q = ypr_to_quaternion(*numbers[3:6])
    else:
        norm = math.sqrt(sum(v * v for v in numbers[3:7]))
        if norm < 1e-9:
            raise ValueError('quaternion must not be zero')
        q = tuple(v / norm for v in numbers[3:7])
    msg = TransformStamped()
    msg.header.frame_id, msg.child_frame_id = parent, child
    t = msg.transform.translation
    t.x, t.y, t.z = numbers[:3]
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = q
    return msg


def main():
    argv = rospy.myargv(sys.argv)[1:]
    try:
        msg = parse_args(argv)
    except ValueError as e:
        sys.stderr.write(f'static_transform_publisher: {e}\n{USAGE}\n')
        sys.exit(2)
    rospy.init_node('static_transform_publisher', anonymous=True)
    warn_unknown_parameters(INTERFACE.parameter_names())
    msg.header.stamp = rospy.Time.now()
    broadcaster = tf2_ros.StaticTransformBroadcaster()
    broadcaster.sendTransform(msg)
    rospy.spin()
