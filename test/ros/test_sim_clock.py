"""project4.ros.sim_clock reads /clock messages as rospy's own subscription does."""
import io

import genpy
import pytest
import rospy
import rospy.rostime
from rosgraph_msgs.msg import Clock

from project4.ros.sim_clock import ClockStamp, set_ros_time, use_lean_clock


def _bytes(secs, nsecs):
    b = io.BytesIO()
    Clock(genpy.Time(secs, nsecs)).serialize(b)
    return b.getvalue()


def test_clock_stamp_is_a_clock_on_the_wire():
    assert ClockStamp._type == Clock._type and ClockStamp._md5sum == Clock._md5sum
    assert ClockStamp._full_text == Clock._full_text


@pytest.mark.parametrize('secs, nsecs', [(0, 0), (12, 345678901), (2 ** 32 - 1, 999999999)])
def test_clock_stamp_reads_what_clock_reads(secs, nsecs):
    raw = _bytes(secs, nsecs)
    theirs = Clock().deserialize(raw).clock
    assert ClockStamp().deserialize(raw).stamp == (theirs.secs, theirs.nsecs) == (secs, nsecs)


def test_a_short_clock_message_is_a_deserialization_error():
    with pytest.raises(genpy.DeserializationError):
        ClockStamp().deserialize(_bytes(3, 4)[:6])


@pytest.fixture
def ros_time():
    """ROS time initialized for the test, put back afterwards."""
    was_initialized = rospy.rostime.is_rostime_initialized()
    before = rospy.rostime._rostime_current
    rospy.rostime.set_rostime_initialized(True)
    yield
    rospy.rostime._rostime_current = before
    rospy.rostime.set_rostime_initialized(was_initialized)


def test_set_ros_time_sets_the_time_rospy_reports(ros_time):
    set_ros_time(ClockStamp().deserialize(_bytes(41, 500000000)))
    now = rospy.get_rostime()
    assert isinstance(now, rospy.Time) and (now.secs, now.nsecs) == (41, 500000000)
    assert rospy.get_time() == 41.5


def test_use_lean_clock_replaces_rospys_clock_subscription(monkeypatch):
    import rospy.impl.simtime as simtime
    monkeypatch.setattr(simtime, 'init_simtime', simtime.init_simtime)    # undone after the test
    original = simtime.init_simtime
    assert use_lean_clock()
    assert simtime.init_simtime is not original
