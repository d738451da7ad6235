"""tf lookups for the nodes: a planar pose (and a sensor mount's orientation), a 3-D mount as a matrix, or
None with the reason; a tf listener whose waits wake on arriving transforms, and which can keep one frame pair
(a node's odometry, odom -> base_link) as a PoseHistory of planar poses instead of tf2 objects."""
import bisect
import math
import threading
import time

import genpy
import numpy as np
import rospy
import tf2_ros

from project4.ros.camera_conversions import transform_to_matrix
from project4.ros.conversions import is_upside_down, transform_to_array
from project4.ros.fast_messages import LazyTFMessage

WAIT_SLICE = 0.05     # [s wall] longest wait between checks of the ROS-time deadline
WALL_GRACE = 5.0      # [s wall] past the timeout: the most a wait lasts when ROS time stands still
NS = 1000000000       # nanoseconds per second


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


class PoseHistory:
    """The planar poses (x [m], y [m], yaw [rad]) of one tf frame pair over time, looked up as tf2's buffer does for
    a direct parent -> child transform: at a stamp within the stored ones, translation and yaw interpolated
    linearly (tf2's slerp of two rotations about z), the latest at stamp 0, none outside (extrapolation).

    Samples older than cache_time [s] behind the newest are dropped (tf2's TF_OLD_DATA), a second sample at a
    stored stamp is ignored, as in tf2's time cache. Stamps are integer nanoseconds."""

    def __init__(self, cache_time=10.0):
        self.cache_ns = int(round(cache_time * NS))
        self.stamps = []     # ascending [ns]
        self.poses = []      # (x, y, yaw) per stamp

    def __len__(self):
        return len(self.stamps)

    def clear(self):
        self.stamps, self.poses = [], []

    def add(self, stamp_ns, x, y, yaw):
        """Store the pose at stamp_ns; False (nothing stored) for a sample too old or at a stored stamp."""
        stamps = self.stamps
        if stamps and stamp_ns < stamps[-1] - self.cache_ns:
            return False
        k = bisect.bisect_left(stamps, stamp_ns)
        if k < len(stamps) and stamps[k] == stamp_ns:
            return False
        stamps.insert(k, stamp_ns)
        self.poses.insert(k, (x, y, yaw))
        old = bisect.bisect_left(stamps, stamps[-1] - self.cache_ns)
        if old > 0:
            del stamps[:old]
            del self.poses[:old]
        return True

    def latest_stamp(self):
        """[ns] of the newest sample (None when empty)."""
        return self.stamps[-1] if self.stamps else None

    def pose_at(self, stamp_ns):
        """((3,) pose at stamp_ns (0: the latest), None) or (None, reason)."""
        stamps = self.stamps
        if not stamps:
            return None, 'no transform received'
        if stamp_ns == 0:
            return np.array(self.poses[-1]), None
        if stamp_ns > stamps[-1] or stamp_ns < stamps[0]:
            side = 'future' if stamp_ns > stamps[-1] else 'past'
            return None, (f'Lookup would require extrapolation into the {side}. Requested time {stamp_ns / NS:.9f} '
                          f'but the data spans {stamps[0] / NS:.9f} .. {stamps[-1] / NS:.9f}')
        k = bisect.bisect_left(stamps, stamp_ns)
        if stamps[k] == stamp_ns:
            return np.array(self.poses[k]), None
        t0, t1 = stamps[k - 1], stamps[k]
        (x0, y0, a0), (x1, y1, a1) = self.poses[k - 1], self.poses[k]
        ratio = (stamp_ns - t0) / (t1 - t0)
        keep = 1.0 - ratio                                  # tf2's translation interpolation
        turn = (a1 - a0 + math.pi) % (2.0 * math.pi) - math.pi
        yaw = (a0 + ratio * turn + math.pi) % (2.0 * math.pi) - math.pi
        return np.array([keep * x0 + ratio * x1, keep * y0 + ratio * y1, yaw]), None


class TfListener:
    """tf2_ros.TransformListener's work (/tf and /tf_static into `buffer`, the buffer cleared when ROS time
    jumps back), and `wait_pose`, a lookup that waits for its transform on a condition notified by every
    arriving /tf message, where tf2_ros.Buffer.lookup_transform polls with rospy.sleep (a wake-up per /clock
    message under simulated time).

    ignore_own: drop, unparsed, the /tf messages this node publishes itself (a node that broadcasts map ->
    odom and never looks it up would otherwise parse and store every one of its own broadcasts).
    track: (parent, child) frames whose /tf transforms go to `history`, a PoseHistory of planar poses (read
    with fast_messages.read_tf_message), instead of the tf2 buffer: wait_pose, pose and latest_stamp of that pair
    read it. Other transforms go to the buffer; a pair tf reaches through other frames is looked up there.
    cache_time [s]: the history's (as the buffer's)."""

    def __init__(self, buffer, ignore_own=False, track=None, cache_time=10.0):
        self.buffer = buffer
        self.changed = threading.Condition()
        self.last_update = rospy.Time.now()
        self.reset_lock = threading.Lock()
        self.own_id = rospy.get_caller_id() if ignore_own else None
        self.track = None if track is None else tuple(f.strip('/') for f in track)
        self.history = None if track is None else PoseHistory(cache_time)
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
            rows = msg.raw_transforms() if self.history is not None and not static else None
            mine = [] if rows is None else [t for t in rows if (t[0].strip('/'), t[1].strip('/')) == self.track]
            others = rows is None or len(mine) < len(rows)
            if others:
                msg.unpack()
        except genpy.DeserializationError as e:
            rospy.logwarn_throttle(5.0, f'tf: dropping a broken TFMessage from {who}: {e}')
            return
        with self.reset_lock:      # as tf2_ros.TransformListener.check_for_reset
            now = rospy.Time.now()
            if now < self.last_update:
                rospy.logwarn(f'Detected jump back in time of {(self.last_update - now).to_sec():f}s. '
                              'Clearing TF buffer.')
                self.clear()
            self.last_update = now
        if mine:
            with self.changed:   # (the history is read under this lock)
                for t in mine:   # (frame_id, child, secs, nsecs, x, y, z, qx, qy, qz, qw): yaw as quaternion_to_yaw
                    self.history.add(t[2] * NS + t[3], t[4], t[5], math.atan2(2.0 * (t[10] * t[9] + t[7] * t[8]),
                                                                               1.0 - 2.0 * (t[8] * t[8] + t[9] * t[9])))
        if others:
            store = self.buffer.set_transform_static if static else self.buffer.set_transform
            for t in msg.transforms:
                if not mine or (t.header.frame_id.strip('/'), t.child_frame_id.strip('/')) != self.track:
                    store(t, who)
        with self.changed:
            self.changed.notify_all()

    def clear(self):
        """Forget every transform (the buffer's and the history's)."""
        self.buffer.clear()
        if self.history is not None:
            with self.changed:
                self.history.clear()

    def _tracks(self, target, source):
        return self.history is not None and (target.strip('/'), source.strip('/')) == self.track and len(self.history)

    def pose(self, target, source, stamp):
        """lookup_pose of the pair at `stamp` (rospy.Time; zero: the latest) without waiting."""
        with self.changed:
            if self._tracks(target, source):
                return self.history.pose_at(stamp.secs * NS + stamp.nsecs)
        return lookup_pose(self.buffer, target, source, stamp, 0.0)

    def latest_stamp(self, target, source):
        """rospy.Time of the latest transform target -> source (tf2's latest common time), or None."""
        with self.changed:
            ns = self.history.latest_stamp() if self._tracks(target, source) else None
        if ns is not None:
            return rospy.Time(ns // NS, ns % NS)
        try:
            return self.buffer.get_latest_common_time(target, source)
        except tf2_ros.TransformException:
            return None

    def wait_pose(self, target, source, stamp, timeout):
        """lookup_pose, waiting up to `timeout` [s of ROS time] for the transform to arrive."""
        start = rospy.get_time()
        wall_end = time.monotonic() + timeout + WALL_GRACE
        stamp_ns = stamp.secs * NS + stamp.nsecs
        with self.changed:
            while True:
                if self._tracks(target, source):
                    pose, error = self.history.pose_at(stamp_ns)
                    if pose is not None:
                        return pose, None
                else:
                    try:
                        return transform_to_array(self.buffer.lookup_transform_core(target, source, stamp)), None
                    except tf2_ros.TransformException as e:
                        error = str(e)
                now = rospy.get_time()
                left = start + timeout - now
                if left <= 0 or now < start or time.monotonic() > wall_end or rospy.is_shutdown():
                    return None, error
                self.changed.wait(min(left, WAIT_SLICE))
