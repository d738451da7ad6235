"""tf lookups for the nodes: a planar pose (and a sensor mount's orientation), a 3-D mount as a matrix, or
None with the reason; and a tf listener whose waits wake on arriving transforms."""
import threading
import time

import genpy
import rospy
import tf2_ros

from project4.ros.camera_conversions import transform_to_matrix
from project4.ros.conversions import is_upside_down, transform_to_array
from project4.ros.fast_messages import LazyTFMessage

WAIT_SLICE = 0.05     # [s wall] longest wait between checks of the ROS-time deadline
WALL_GRACE = 5.0      # [s wall] past the timeout: the most a wait lasts when ROS time stands still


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


class TfListener:
    """tf2_ros.TransformListener's work (/tf and /tf_static into `buffer`, the buffer cleared when ROS time
    jumps back), and `wait_pose`, a lookup that waits for its transform on a condition notified by every
    arriving /tf message, where tf2_ros.Buffer.lookup_transform polls with rospy.sleep (a wake-up per /clock
    message under simulated time).

    ignore_own: drop, unparsed, the /tf messages this node publishes itself (a node that broadcasts map ->
    odom and never looks it up would otherwise parse and store every one of its own broadcasts)."""

    def __init__(self, buffer, ignore_own=False):
        self.buffer = buffer
        self.changed = threading.Condition()
        self.last_update = rospy.Time.now()
        self.reset_lock = threading.Lock()
        self.own_id = rospy.get_caller_id() if ignore_own else None
        self.subs = [rospy.Subscriber('/tf', LazyTFMessage, self._on_tf, callback_args=False),
                     rospy.Subscriber('/tf_static', LazyTFMessage, self._on_tf, callback_args=True)]

    def unregister(self):
        """Stop listening (the buffer keeps what it has)."""
        for sub in self.subs:
            sub.unregister()
        self.subs = []

    def _on_tf(self, msg, static):
        who = msg._connection_header.get('callerid', 'default_authority')
        if who == self.own_id:
            return
        try:
            msg.unpack()
        except genpy.DeserializationError as e:
            rospy.logwarn_throttle(5.0, f'tf: dropping a broken TFMessage from {who}: {e}')
            return
        with self.reset_lock:      # as tf2_ros.TransformListener.check_for_reset
            now = rospy.Time.now()
            if now < self.last_update:
                rospy.logwarn(f'Detected jump back in time of {(self.last_update - now).to_sec():f}s. '
                              'Clearing TF buffer.')
                self.buffer.clear()
            self.last_update = now
        store = self.buffer.set_transform_static if static else self.buffer.set_transform
        for t in msg.transforms:
            store(t, who)
        with self.changed:
            self.changed.notify_all()

    def wait_pose(self, target, source, stamp, timeout):
        """lookup_pose, waiting up to `timeout` [s of ROS time] for the transform to arrive."""
        start = rospy.get_time()
        wall_end = time.monotonic() + timeout + WALL_GRACE
        with self.changed:
            while True:
                try:
                    return transform_to_array(self.buffer.lookup_transform_core(target, source, stamp)), None
                except tf2_ros.TransformException as e:
                    error = str(e)
                now = rospy.get_time()
                left = start + timeout - now
                if left <= 0 or now < start or time.monotonic() > wall_end or rospy.is_shutdown():
                    return None, error
                self.changed.wait(min(left, WAIT_SLICE))
