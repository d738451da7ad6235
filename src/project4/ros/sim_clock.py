"""Simulated time for rospy nodes with less work per /clock message than rospy's own subscription.

Under /use_sim_time, rospy.init_node subscribes to /clock (rospy.impl.simtime): each message is read with a 64 kB
socket read, deserialized into a rosgraph_msgs/Clock holding a genpy.Time, and _set_rostime then builds a second
rospy.Time from it before it sets ROS time and notifies the threads waiting on it (rospy.sleep, rospy.Rate). At
the simulator's or `rosbag play --clock`'s 100 Hz and more this is a steady cost of every node, beside its own
work. `use_lean_clock()`, called before rospy.init_node, makes init_node subscribe with `ClockStamp` instead:
the message's two uint32 (secs, nsecs) are unpacked in its deserialize, and the callback builds the one
rospy.Time that becomes ROS time, then notifies the waiters as rospy does. Without /use_sim_time nothing changes.
"""
import logging
import struct

import genpy
import rospy
import rospy.impl.simtime as simtime
import rospy.rostime as rostime
import rospy.topics
from rosgraph_msgs.msg import Clock

CLOCK_READ_SIZE = 1024   # [bytes] per socket read of /clock: 85 messages of 12 bytes (length and stamp)
_STAMP = struct.Struct('<2I')


class ClockStamp(Clock):
    """rosgraph_msgs/Clock (same type and md5sum) deserialized into `stamp`, the (secs, nsecs) pair, instead of a
    genpy.Time in `clock` (None): for the /clock subscription of use_lean_clock, not for publishing."""
    __slots__ = ('stamp',)

    def __init__(self):   # (no genpy default construction)
        self.clock = None
        self.stamp = (0, 0)

    def deserialize(self, str):   # noqa: A002 (genpy's argument name)
        try:
            self.stamp = _STAMP.unpack_from(str)
        except struct.error as e:       # a short message, as genpy reports it
            raise genpy.DeserializationError(e) from e
        return self


def set_ros_time(msg):
    """The /clock callback: ROS time becomes the ClockStamp's stamp, and the threads waiting on ROS time wake
    (rospy.rostime._set_rostime's work with one rospy.Time built)."""
    rostime._rostime_current = rostime.Time(*msg.stamp)
    with rostime._rostime_cond:
        rostime._rostime_cond.notify_all()


def _init_simtime():
    """rospy.impl.simtime.init_simtime with the ClockStamp subscription (rospy.init_node calls it)."""
    logger = logging.getLogger('rospy.simtime')
    try:
        if simtime._is_use_simtime():
            simtime._clock_sub = rospy.topics.Subscriber(simtime._ROSCLOCK, ClockStamp, set_ros_time, queue_size=1,
                                                         buff_size=CLOCK_READ_SIZE)
            logger.info('connected to core topic %s', simtime._ROSCLOCK)
            rostime._set_rostime(rostime.Time(0, 0))
        else:
            logger.info('%s is not set, will not subscribe to simulated time [%s] topic', simtime._USE_SIMTIME,
                        simtime._ROSCLOCK)
        rostime.set_rostime_initialized(True)
        return True
    except Exception as e:   # as rospy: init_node reports the failure
        logger.error('Unable to initialize %s: %s', simtime._ROSCLOCK, e)
        return False


def use_lean_clock():
    """Before rospy.init_node: subscribe to /clock with ClockStamp. Returns False (rospy's own subscription kept)
    when this rospy lacks the internals it replaces."""
    needed = ((rostime, '_rostime_cond'), (rostime, '_rostime_current'), (rostime, '_set_rostime'),
              (simtime, 'init_simtime'), (simtime, '_is_use_simtime'), (simtime, '_ROSCLOCK'),
              (simtime, '_USE_SIMTIME'))
    if not all(hasattr(module, name) for module, name in needed):
        return False
    simtime.init_simtime = _init_simtime
    return True
