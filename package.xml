<?xml version="1.0"?>
<package format="2">
  <name>project4</name>
  <version>0.1.0</version>
  <description>
    A pure-Python 1/10-scale racecar stack: Box2D simulator, map server, PL-ICP laser scan matcher,
    AMCL, particle-filter SLAM, waypoint selection, car-like RRT and path tracking.
  </description>
  <maintainer email="project4@example.com">project4 developers</maintainer>
  <license>BSD</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>ackermann_msgs</exec_depend>
  <test_depend>rostest</test_depend>
</package>
