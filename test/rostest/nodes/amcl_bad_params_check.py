#!/usr/bin/env python3
"""rostest: an amcl node given odom_model_type 'ackermann' exits at start (never advertises amcl_pose)."""
import sys
import time
import unittest

import rosgraph
import rospy
import rostest


class AmclBadParams(unittest.TestCase):
    def test_node_exits(self):
        rospy.init_node('amcl_bad_params_check')
        master = rosgraph.Master('/amcl_bad_params_check')
        time.sleep(5.0)   # ample time to start, read its parameters and exit
        nodes = {n for _, users in master.getSystemState()[0] + master.getSystemState()[1] for n in users}
        self.assertNotIn('/amcl_bad', nodes, 'amcl with an unknown odom_model_type is still running')
        topics = [t for t, _ in master.getPublishedTopics('')]
        self.assertNotIn('/amcl_pose', topics)


if __name__ == '__main__':
    rostest.rosrun('project4', 'amcl_bad_params_check', AmclBadParams, sys.argv)
