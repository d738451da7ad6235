"""The odometry pair kept as a PoseHistory reads and interpolates as tf2's buffer does, and read_tf_message gives
the values genpy gives."""
import io

import genpy
import numpy as np
import pytest
import rospy
import tf2_py
from tf2_msgs.msg import TFMessage

from project4.ros.conversions import array_to_transform, transform_to_array
from project4.ros.fast_messages import LazyTFMessage, read_tf_message
from project4.ros.tf_lookup import NS, PoseHistory, TfListener
from project4.testing import seeded_rng


def _transforms(rng, n, parent='odom', child='base_link', t0=100.0, dt=0.025):
    poses = np.column_stack([np.cumsum(rng.normal(0.05, 0.01, n)), np.cumsum(rng.normal(0.0, 0.01, n)),
                             np.cumsum(rng.normal(0.0, 0.4, n))])        # yaw unwrapped: it crosses +-pi
    stamps = [rospy.Time.from_sec(t0 + k * dt + rng.uniform(0, 0.003)) for k in range(n)]
    return [array_to_transform(p, parent, child, s) for p, s in zip(poses, stamps)]


def _bytes(msg):
    b = io.BytesIO()
    msg.serialize(b)
    return b.getvalue()


@pytest.mark.parametrize('frames', [('odom', 'base_link'), ('/car1/odom', 'car1/base_link'), ('mäp', '')])
def test_read_tf_message_gives_genpys_values(frames):
    ts = _transforms(seeded_rng(1), 3, *frames)
    ts[1].transform.translation.z, ts[1].transform.rotation.x = 0.25, 0.1    # any 3-D transform
    ts[1].header.seq = 7
    raw = _bytes(TFMessage(ts))
    rows = read_tf_message(raw)
    back = TFMessage().deserialize(raw).transforms
    assert len(rows) == len(back) == 3
    for row, t in zip(rows, back):
        tr, q = t.transform.translation, t.transform.rotation
        assert row == (t.header.frame_id, t.child_frame_id, t.header.stamp.secs, t.header.stamp.nsecs,
                       tr.x, tr.y, tr.z, q.x, q.y, q.z, q.w)
    lazy = LazyTFMessage().deserialize(raw)
    assert lazy.raw_transforms() == rows
    assert len(lazy.unpack().transforms) == 3 and lazy.raw_transforms() is None


def test_read_tf_message_of_broken_bytes_is_a_deserialization_error():
    raw = _bytes(TFMessage(_transforms(seeded_rng(2), 2)))
    for cut in (2, 30, len(raw) - 1):
        with pytest.raises(genpy.DeserializationError):
            read_tf_message(raw[:cut])
    assert read_tf_message(_bytes(TFMessage([]))) == []


def _pair(n, seed):
    """A PoseHistory and a tf2 buffer holding the same n odom -> base_link transforms (sent out of order)."""
    rng = seeded_rng(seed)
    ts = _transforms(rng, n)
    core = tf2_py.BufferCore(rospy.Duration(30.0))
    history = PoseHistory(30.0)
    for k in rng.permutation(n):
        t = ts[k]
        core.set_transform(t, 'test')
        x, y, yaw = transform_to_array(t)
        history.add(t.header.stamp.secs * NS + t.header.stamp.nsecs, x, y, yaw)
    return ts, core, history


def _tf2(core, stamp):
    try:
        return transform_to_array(core.lookup_transform_core('odom', 'base_link', stamp))
    except tf2_py.TransformException:
        return None


def _same(a, b):
    return np.hypot(*(a[:2] - b[:2])) < 1e-9 and abs((a[2] - b[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-9


def test_history_lookups_agree_with_tf2_between_at_and_beyond_the_stamps():
    ts, core, history = _pair(60, 3)
    rng = seeded_rng(4)
    first, last = ts[0].header.stamp.to_sec(), ts[-1].header.stamp.to_sec()
    stamps = [t.header.stamp for t in ts] + [rospy.Time.from_sec(s) for s in rng.uniform(first, last, 200)]
    for stamp in stamps + [rospy.Time(0)]:
        ours, error = history.pose_at(stamp.secs * NS + stamp.nsecs)
        assert error is None and _same(ours, _tf2(core, stamp)), stamp
    for outside in (first - 0.01, last + 0.001):
        stamp = rospy.Time.from_sec(outside)
        ours, error = history.pose_at(stamp.secs * NS + stamp.nsecs)
        assert ours is None and 'extrapolation' in error and _tf2(core, stamp) is None


def test_history_drops_samples_older_than_its_cache_and_repeated_stamps():
    h = PoseHistory(1.0)
    assert h.pose_at(5 * NS) == (None, 'no transform received')
    assert h.add(10 * NS, 1.0, 0.0, 0.0)
    assert not h.add(10 * NS, 2.0, 0.0, 0.0)              # a second sample at a stored stamp: ignored
    assert h.add(11 * NS, 2.0, 0.0, 0.0) and h.add(int(11.5 * NS), 3.0, 0.0, 0.0)
    assert h.pose_at(10 * NS)[0] is None                   # more than 1 s behind the newest: dropped
    assert not h.add(10 * NS, 1.0, 0.0, 0.0)               # and not taken again
    assert h.pose_at(int(11.25 * NS))[0][0] == pytest.approx(2.5)
    assert h.latest_stamp() == int(11.5 * NS) and len(h) == 2
    h.clear()
    assert len(h) == 0 and h.latest_stamp() is None


@pytest.fixture
def ros_time():
    """ROS time initialized (at 200 s) for the test, put back afterwards."""
    was_initialized = rospy.rostime.is_rostime_initialized()
    before = rospy.rostime._rostime_current
    rospy.rostime.set_rostime_initialized(True)
    rospy.rostime._set_rostime(rospy.Time(200))
    yield
    rospy.rostime._rostime_current = before
    rospy.rostime.set_rostime_initialized(was_initialized)


def _listener():
    """A TfListener tracking odom -> base_link, over a tf2 BufferCore, not subscribed (its callback fed by hand)."""
    import threading
    listener = TfListener.__new__(TfListener)
    listener.buffer = tf2_py.BufferCore(rospy.Duration(30.0))
    listener.changed = threading.Condition()
    listener.last_update = rospy.Time(0)
    listener.reset_lock = threading.Lock()
    listener.own_id = None
    listener.track = ('odom', 'base_link')
    listener.history = PoseHistory(30.0)
    return listener


def _lazy(transforms, who='/scan_matcher'):
    msg = LazyTFMessage().deserialize(_bytes(TFMessage(transforms)))
    msg._connection_header = {'callerid': who}
    return msg


def test_listener_keeps_the_tracked_pair_in_its_history_and_the_others_in_tf2(ros_time):
    listener = _listener()
    ts = _transforms(seeded_rng(5), 4)
    other = array_to_transform([1.0, 2.0, 0.5], 'map', 'odom', ts[0].header.stamp)
    listener._on_tf(_lazy(ts[:2]), False)
    listener._on_tf(_lazy([other, ts[2]]), False)            # a message of both kinds
    listener._on_tf(_lazy([ts[3]]), False)
    for t in ts:
        pose, error = listener.pose('odom', 'base_link', t.header.stamp)
        assert error is None and _same(pose, transform_to_array(t))
    pose, error = listener.wait_pose('/odom', 'base_link', ts[1].header.stamp, 0.0)
    assert error is None and _same(pose, transform_to_array(ts[1]))
    assert listener.latest_stamp('odom', 'base_link') == ts[3].header.stamp
    assert _same(transform_to_array(listener.buffer.lookup_transform_core('map', 'odom', rospy.Time(0))),
                 np.array([1.0, 2.0, 0.5]))
    with pytest.raises(tf2_py.TransformException):          # the tracked pair is not in tf2
        listener.buffer.lookup_transform_core('odom', 'base_link', rospy.Time(0))
    listener.clear()
    assert len(listener.history) == 0
