"""explorer: drive the loop by itself with follow-the-gap (project4.control.follow_the_gap) while SLAM maps it.

Subscribes scan (sensor_msgs/LaserScan); tf ~odom_frame -> ~base_frame (to count laps, no ground truth).
Publishes ~drive_topic (ackermann_msgs/AckermannDriveStamped, default the course's nav_0 input).
After ~laps laps (0: never) it stops the car and shuts down (mark it required in a launch file to end the
run, so the slam node's ~save_on_shutdown writes the map). Parameters: project4.control.explorer_config.
ExplorerConfig (FollowTheGapConfig's, plus ~wait_for_frame: when set, the car stays still until tf
wait_for_frame -> ~base_frame exists, e.g. `map` so that mapping runs before the car moves; '' = drive at once;
~tf_timeout [s] for each tf lookup).
"""
import numpy as np
import rospy
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from sensor_msgs.msg import LaserScan

from project4.control.follow_the_gap import LapCounter, follow_the_gap
from project4.control.explorer_config import ExplorerConfig
from project4.ros.conversions import scan_from_msg
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.tf_lookup import lookup_pose

WARN_PERIOD = 5.0


INTERFACE = NodeInterface(
    executable='explorer',
    summary='Drives an unknown loop by itself with follow-the-gap (project4.control.follow_the_gap) while SLAM '
            'maps it, and stops after ~laps laps.',
    usage='rosrun project4 explorer',
    config=ExplorerConfig,
    subscribes=(Topic('scan', 'sensor_msgs/LaserScan', 'the laser scans it steers by'),),
    publishes=(Topic('vesc/high_level/ackermann_cmd_mux/input/nav_0', 'ackermann_msgs/AckermannDriveStamped',
                     'drive commands', param='drive_topic'),),
    tf_needs=(Transform('~odom_frame', '~base_frame', 'odometry, to count laps'),
              Transform('~wait_for_frame', '~base_frame', 'the car waits until it exists', when='~wait_for_frame')),
)


def float32_safe(value, limit):
    """value clipped to +-limit so that it stays within the limit after the float32 of a message."""
    lim = np.float32(limit)
    if float(lim) > limit:
        lim = np.nextafter(lim, np.float32(0))
    return float(np.clip(value, -float(lim), float(lim)))


class ExplorerNode:
    def __init__(self, config):
        self.config = config
        self.wait_for_frame = config.wait_for_frame
        self.started = not self.wait_for_frame
        self.laps = LapCounter(config.lap_min_distance, config.lap_radius)
        self.done = False
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.pub = rospy.Publisher(config.drive_topic, AckermannDriveStamped, queue_size=1)
        self.sub = rospy.Subscriber('scan', LaserScan, self.on_scan, queue_size=1, buff_size=2 ** 22)

    def drive(self, steering, speed):
        msg = AckermannDriveStamped()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.config.base_frame
        msg.drive.steering_angle = float32_safe(steering, self.config.max_steering)
        msg.drive.speed = float(speed)
        self.pub.publish(msg)

    def on_scan(self, msg):
        if self.done:
            self.drive(0.0, 0.0)
            return
        if not self.started:
            self.started = self.tf_buffer.can_transform(self.wait_for_frame, self.config.base_frame, rospy.Time(0))
            if not self.started:
                rospy.loginfo_throttle(WARN_PERIOD, f'explorer: waiting for tf {self.wait_for_frame} -> '
                                                    f'{self.config.base_frame} before driving')
                self.drive(0.0, 0.0)
                return
            rospy.loginfo(f'explorer: tf {self.wait_for_frame} -> {self.config.base_frame} is up, driving')
        try:
            scan = scan_from_msg(msg)
            steering, speed = follow_the_gap(scan.ranges, scan.angles, self.config)
        except ValueError as e:
            rospy.logwarn_throttle(WARN_PERIOD, f'explorer: scan ignored: {e}')
            self.drive(0.0, 0.0)
            return
        self.drive(steering, speed)
        pose, error = lookup_pose(self.tf_buffer, self.config.odom_frame, self.config.base_frame, rospy.Time(0),
                                  self.config.tf_timeout)
        if pose is None:
            rospy.logwarn_throttle(WARN_PERIOD, f'explorer: no odometry tf yet: {error}')
            return
        if self.laps.update(pose):
            rospy.loginfo(f'explorer: lap {self.laps.laps} done')
            if self.config.laps and self.laps.laps >= self.config.laps:
                self.done = True
                self.drive(0.0, 0.0)
                rospy.signal_shutdown('laps done')


def main():
    rospy.init_node('explorer')
    ExplorerNode(load_config_or_exit(ExplorerConfig))
    rospy.spin()
