"""The run recorder of tools/evaluate: subscribes to what a lap is scored on (ground truth, AMCL pose, odometry,
collisions, the main node's result/state, planned path, waypoints) and keeps it as numpy-ready lists."""
import json
import threading

import numpy as np
import rospy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import String, UInt32
from visualization_msgs.msg import MarkerArray

from project4.ros.conversions import pose_to_array


class Recorder:
    """Collects the topics the score needs (thread-safe appends from rospy callbacks).

    truth, amcl, odom: lists of (t [s], x [m], y [m], theta [rad]) (ground truth / AMCL in map, odometry in
    odom); collisions: the simulator's count; result (dict), state (str): the main node's; path (P, 3) and
    waypoints (W, 2) [m] in map, or None until received.
    """

    def __init__(self):
        self.lock = threading.Lock()
        self.truth, self.amcl, self.odom, self.path, self.waypoints = [], [], [], None, None
        self.collisions = 0
        self.result = None
        self.state = None
        self._p = pose_to_array
        self.subs = [
            rospy.Subscriber('/ground_truth/odom', Odometry, self.on_truth, queue_size=200),
            rospy.Subscriber('/amcl_pose', PoseWithCovarianceStamped, self.on_amcl, queue_size=50),
            rospy.Subscriber('/odom', Odometry, self.on_odom, queue_size=50),
            rospy.Subscriber('/simulator/collisions', UInt32, self.on_collisions, queue_size=10),
            rospy.Subscriber('/slam_main/result', String, self.on_result, queue_size=1),
            rospy.Subscriber('/slam_main/state', String, self.on_state, queue_size=5),
            rospy.Subscriber('/planned_path', Path, self.on_path, queue_size=1),
            rospy.Subscriber('/waypoints', MarkerArray, self.on_waypoints, queue_size=1),
        ]

    @classmethod
    def start(cls, name='evaluate'):
        """rospy.init_node(name) (anonymous, no signal handlers: the caller owns them) and a Recorder."""
        rospy.init_node(name, anonymous=True, disable_signals=True)
        return cls()

    def stop(self):
        """Shut this process's node down; returns the ROS time [s] (the simulated time) at the stop."""
        now = rospy.get_time()
        rospy.signal_shutdown('done')
        return now

    def on_truth(self, msg):
        with self.lock:
            self.truth.append((msg.header.stamp.to_sec(), *self._p(msg.pose.pose)))

    def on_amcl(self, msg):
        with self.lock:
            self.amcl.append((msg.header.stamp.to_sec(), *self._p(msg.pose.pose)))

    def on_odom(self, msg):
        with self.lock:
            self.odom.append((msg.header.stamp.to_sec(), *self._p(msg.pose.pose)))

    def on_collisions(self, msg):
        self.collisions = max(self.collisions, int(msg.data))

    def on_result(self, msg):
        self.result = json.loads(msg.data)

    def on_state(self, msg):
        self.state = msg.data

    def on_path(self, msg):
        self.path = np.array([self._p(p.pose) for p in msg.poses])

    def on_waypoints(self, msg):
        for m in msg.markers:
            if m.ns == 'waypoints':
                self.waypoints = np.array([[p.x, p.y] for p in m.points])
