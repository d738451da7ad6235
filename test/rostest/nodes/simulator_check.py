#!/usr/bin/env python3
"""rostest node: the simulator's topics, rates (in simulated time), collisions, teleport and reset."""
import threading
import time
import unittest

import rospy
import rostest
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Pose2D
from nav_msgs.msg import OccupancyGrid, Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import Header, UInt32
from std_srvs.srv import Empty

from project4.maps import load_map

CMD_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'


class Collector:
    """Keeps every message of one topic."""

    def __init__(self, topic, msg_type):
        self.msgs = []
        self.lock = threading.Lock()
        self.sub = rospy.Subscriber(topic, msg_type, self.on_msg, queue_size=200)

    def on_msg(self, msg):
        with self.lock:
            self.msgs.append(msg)

    def wait_for(self, count, timeout=30.0):
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                if len(self.msgs) >= count:
                    return list(self.msgs)
            time.sleep(0.05)
        raise AssertionError(f'{self.sub.name}: {len(self.msgs)} of {count} messages within {timeout} s')

    def latest(self):
        with self.lock:
            return self.msgs[-1] if self.msgs else None


class SimulatorCheck(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node('simulator_check')
        cls.expected = load_map(rospy.get_param('~map'))
        cls.truth = Collector('/ground_truth/odom', Odometry)
        cls.collisions = Collector('/simulator/collisions', UInt32)

    def test_1_ackermann_md5sum(self):
        self.assertEqual(AckermannDriveStamped._md5sum, '1fd5d7f58889cefd44d29f6653240d0c')

    def test_2_map(self):
        msg = rospy.wait_for_message('/map', OccupancyGrid, timeout=30.0)
        self.assertEqual((msg.info.width, msg.info.height), (self.expected.width, self.expected.height))
        self.assertAlmostEqual(msg.info.resolution, self.expected.resolution, places=6)

    def test_3_sensors_at_their_rates(self):
        scans = Collector('/scan', LaserScan)
        encoders = Collector('/wheel_encoders', JointState)
        imu = Collector('/imu', Imu)
        clock = rospy.wait_for_message('/clock', Clock, timeout=30.0)
        # Scans stamped before that clock message may still be in flight: count from the first after it.
        got = scans.wait_for(90)
        # a clock published after these scans arrived is at or past all their stamps (the simulator publishes
        # /clock before any message it stamps; connections differ, so only "after" orders the two topics)
        later = rospy.wait_for_message('/clock', Clock, timeout=30.0)
        self.assertLessEqual(max(m.header.stamp for m in got), later.clock)
        got = [m for m in got if m.header.stamp >= clock.clock][:81]
        if len(got) < 81:
            got = [m for m in scans.wait_for(len(got) + 90) if m.header.stamp >= clock.clock][:81]
        span = (got[-1].header.stamp - got[0].header.stamp).to_sec()
        self.assertAlmostEqual(80.0 / span, 40.0, delta=0.5)  # 40 Hz of simulated time
        self.assertEqual(got[0].header.stamp.nsecs % 5000000, 0)  # stamps on the 200 Hz physics grid
        for msg in got:
            self.assertEqual(len(msg.ranges), 1081)
            self.assertEqual(msg.header.frame_id, 'laser')
        self.assertAlmostEqual(got[0].angle_min, -2.356194, places=5)
        self.assertAlmostEqual(got[0].angle_max, 2.356194, places=5)
        self.assertAlmostEqual(got[0].range_max, 10.0)
        enc = encoders.wait_for(51)[:51]
        self.assertAlmostEqual(50.0 / (enc[-1].header.stamp - enc[0].header.stamp).to_sec(), 50.0, delta=0.5)
        self.assertEqual(list(enc[0].name), ['rear_left_wheel', 'rear_right_wheel'])
        samples = imu.wait_for(101)[:101]
        self.assertAlmostEqual(100.0 / (samples[-1].header.stamp - samples[0].header.stamp).to_sec(), 100.0,
                               delta=1.0)
        self.assertEqual(samples[0].header.frame_id, 'base_link')
        self.assertEqual(samples[0].orientation_covariance[0], -1.0)
        self.assertAlmostEqual(samples[0].linear_acceleration.z, 9.81, delta=0.5)
        truth = self.truth.wait_for(1)[-1]
        self.assertEqual((truth.header.frame_id, truth.child_frame_id), ('map', 'base_link'))

    def test_4_static_laser_tf(self):
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        t = buffer.lookup_transform('base_link', 'laser', rospy.Time(0), rospy.Duration(10.0))
        tr = t.transform.translation
        self.assertAlmostEqual(tr.x, 0.265)
        self.assertAlmostEqual(tr.z, 0.075)
        # ~publish_odom_tf is false by default: no odom -> base_link from the simulator
        self.assertFalse(buffer.can_transform('odom', 'base_link', rospy.Time(0), rospy.Duration(1.0)))

    def test_5_wall_collision_is_counted_and_reset(self):
        teleport = rospy.Publisher('/simulator/teleport', Pose2D, queue_size=1, latch=True)
        cmd = rospy.Publisher(CMD_TOPIC, AckermannDriveStamped, queue_size=1)
        end = time.time() + 10.0
        while (teleport.get_num_connections() == 0 or cmd.get_num_connections() == 0) and time.time() < end:
            time.sleep(0.05)
        before = self.collisions.wait_for(1)[-1].data
        teleport.publish(Pose2D(3.0, 12.0, 0.0))  # 1.0 m of free space ahead of the car's front
        end = time.time() + 10.0
        while time.time() < end and abs(self.truth.latest().pose.pose.position.x - 3.0) > 0.01:
            time.sleep(0.05)
        self.assertAlmostEqual(self.truth.latest().pose.pose.position.x, 3.0, delta=0.01)
        msg = AckermannDriveStamped()
        msg.drive.speed = 1.0
        end = time.time() + 30.0
        while time.time() < end and self.collisions.latest().data == before:
            cmd.publish(msg)
            time.sleep(0.05)
        self.assertEqual(self.collisions.latest().data, before + 1)
        self.assertLess(self.truth.latest().pose.pose.position.x, 4.4 - 0.4)  # stopped by the wall
        rospy.wait_for_service('/simulator/reset', timeout=10.0)
        rospy.ServiceProxy('/simulator/reset', Empty)()
        time.sleep(0.5)
        pose = self.truth.latest().pose.pose.position
        self.assertAlmostEqual(pose.x, -3.5, delta=0.01)
        self.assertAlmostEqual(pose.y, 12.0, delta=0.01)

    def test_6_lockstep_with_sync_topic(self):
        # simulator.test sets ~sync_topic /sync_probe and ~sync_timeout 3 s (~sync_lead: the default 0.1 s); nothing published on
        # it until now, so the earlier tests ran free
        clock = Collector('/clock', Clock)
        probe = rospy.Publisher('/sync_probe', Header, queue_size=1)
        end = time.time() + 10.0
        while probe.get_num_connections() == 0 and time.time() < end:
            time.sleep(0.05)
        now = clock.wait_for(1)[-1].clock
        probe.publish(Header(stamp=now))
        time.sleep(1.0)  # 1 s of sim time at real_time_factor 1 without the lockstep
        ahead = (clock.latest().clock - now).to_sec()
        self.assertGreaterEqual(ahead, 0.05)        # it ran up to the lead ...
        self.assertLessEqual(ahead, 0.1 + 0.01)     # ... and waits there for the consumer
        probe.publish(Header(stamp=now + rospy.Duration(1.0)))
        end = time.time() + 10.0
        while time.time() < end and (clock.latest().clock - now).to_sec() < 1.05:
            time.sleep(0.05)
        self.assertGreaterEqual((clock.latest().clock - now).to_sec(), 1.05)  # released by the newer stamp
        time.sleep(1.0)  # less than sync_timeout: still held at the new stamp + lead
        self.assertLessEqual((clock.latest().clock - now).to_sec(), 1.0 + 0.1 + 0.01)

    def test_7_lockstep_waits_for_the_slowest_of_several_topics(self):
        # simulator.test lists /sync_probe_2 in ~sync_topic too, unheard of until now: from its first message on,
        # the clock waits for the older of the two newest stamps
        clock = Collector('/clock', Clock)
        probes = [rospy.Publisher(topic, Header, queue_size=1) for topic in ('/sync_probe', '/sync_probe_2')]
        end = time.time() + 10.0
        while any(p.get_num_connections() == 0 for p in probes) and time.time() < end:
            time.sleep(0.05)
        now = clock.wait_for(1)[-1].clock
        probes[0].publish(Header(stamp=now + rospy.Duration(2.0)))
        probes[1].publish(Header(stamp=now + rospy.Duration(1.0)))
        for limit in (1.0, 2.0):
            end = time.time() + 10.0
            while time.time() < end and (clock.latest().clock - now).to_sec() < limit + 0.05:
                time.sleep(0.05)
            time.sleep(1.0)  # less than sync_timeout: held at the slower topic's stamp + lead
            ahead = (clock.latest().clock - now).to_sec()
            self.assertGreaterEqual(ahead, limit + 0.05)
            self.assertLessEqual(ahead, limit + 0.1 + 0.01)
            probes[1].publish(Header(stamp=now + rospy.Duration(2.0)))  # the slower one catches up


if __name__ == '__main__':
    rostest.rosrun('project4', 'simulator_check', SimulatorCheck)
