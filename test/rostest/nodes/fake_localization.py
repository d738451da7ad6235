#!/usr/bin/env python3
"""Test stand-in for AMCL (as ROS fake_localization): amcl_pose and tf map -> odom from the ground truth.

map -> odom = ground truth (+) (-)(odom -> base_link at the same stamp), so the tree map -> odom -> base_link
matches the true pose. For wiring tests of slam_main only: nothing that drives reads ground truth itself.
Frames: ~global_frame_id, ~odom_frame_id, ~base_frame_id (amcl's parameters; map, odom, base_link).
"""
import project4.ros  # noqa: F401  (first: numpy's BLAS on one thread, project4/ros/__init__.py)
import rospy
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry

from project4.geometry import compose, inverse
from project4.ros.conversions import array_to_pose, array_to_transform, pose_to_array, transform_to_array


class FakeLocalization:
    def __init__(self):
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.broadcaster = tf2_ros.TransformBroadcaster()
        self.map_frame = rospy.get_param('~global_frame_id', 'map')
        self.odom_frame = rospy.get_param('~odom_frame_id', 'odom')
        self.base_frame = rospy.get_param('~base_frame_id', 'base_link')
        self.pub = rospy.Publisher('amcl_pose', PoseWithCovarianceStamped, queue_size=5)
        self.sub = rospy.Subscriber('ground_truth/odom', Odometry, self.on_truth, queue_size=5)
        self.count = 0

    def on_truth(self, msg):
        self.count += 1
        if self.count % 2:  # ~25 Hz, like AMCL
            return
        truth = pose_to_array(msg.pose.pose)
        odom = None
        for stamp in (msg.header.stamp, rospy.Time(0)):
            try:
                odom = transform_to_array(self.buffer.lookup_transform(self.odom_frame, self.base_frame, stamp))
                break
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                continue
        if odom is None:
            return
        self.broadcaster.sendTransform(array_to_transform(compose(truth, inverse(odom)), self.map_frame,
                                                          self.odom_frame,
                                                          msg.header.stamp + rospy.Duration(0.1)))
        out = PoseWithCovarianceStamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = self.map_frame
        out.pose.pose = array_to_pose(truth)
        self.pub.publish(out)


if __name__ == '__main__':
    rospy.init_node('fake_localization')
    FakeLocalization()
    rospy.spin()
