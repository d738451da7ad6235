<launch>
  <!-- laser_scan_matcher: PL-ICP laser odometry scan (+ imu, + wheel odometry) -> odom, pose2D and
       tf odom -> base_link, in the launch's namespace (/scan, /odom at the root). Needs tf base_link -> laser
       (the simulator publishes it). Run only one odom source with publish_tf true (this or the odometry node). -->
  <arg name="use_imu" default="true" doc="yaw increment from the gyro"/>
  <arg name="imu_topic" default="imu" doc="sensor_msgs/Imu input (laser_scan_matcher's imu/data)"/>
  <arg name="use_odom" default="false" doc="wheel odometry as prediction"/>
  <arg name="wheel_odom_topic" default="wheel_odom" doc="nav_msgs/Odometry input when use_odom"/>
  <arg name="use_vel" default="true" doc="constant-velocity prediction from the last match"/>
  <arg name="publish_tf" default="true" doc="broadcast tf odom -> base_link"/>
  <arg name="scan_topic" default="scan"/>
  <arg name="frame_prefix" default="" doc="prefix of the tf frames odom and base_link, e.g. car1/"/>
  <node pkg="project4" type="laser_scan_matcher" name="laser_scan_matcher" output="screen">
    <rosparam command="load" file="$(find project4)/config/laser_scan_matcher.yaml"/>
    <param name="use_imu" value="$(arg use_imu)"/>
    <param name="use_odom" value="$(arg use_odom)"/>
    <param name="odom_topic" value="$(arg wheel_odom_topic)"/>
    <param name="use_vel" value="$(arg use_vel)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="fixed_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
    <remap from="scan" to="$(arg scan_topic)"/>
    <remap from="imu/data" to="$(arg imu_topic)"/>
  </node>
</launch>
