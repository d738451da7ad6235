<?xml version="1.0"?>
<package format="2">
  <name>ackermann_msgs</name>
  <version>1.0.2</version>
  <description>Ackermann steering messages, wire-compatible with upstream ackermann_msgs (built by project4's set-up).</description>
  <maintainer email="project4@example.com">project4 developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_depend>std_msgs</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>std_msgs</exec_depend>
</package>
