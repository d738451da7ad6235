<launch>
  <!-- odometry: dead reckoning from wheel_encoders (+ imu) -> odom and tf odom -> base_link (topics in the
       launch's namespace).
       An alternative odom source to the scan matcher: run only one of them with publish_tf true. -->
  <arg name="use_imu" default="false" doc="heading from the gyro yaw rate"/>
  <arg name="publish_tf" default="true" doc="broadcast tf odom -> base_link"/>
  <arg name="slip_factor" default="1.0" doc="c in dtheta = (ds_r - ds_l) / (c B)"/>
  <arg name="frame_prefix" default="" doc="prefix of the tf frames odom and base_link, e.g. car1/"/>
  <node pkg="project4" type="odometry" name="odometry" output="screen">
    <rosparam command="load" file="$(find project4)/config/odometry.yaml"/>
    <param name="use_imu" value="$(arg use_imu)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="slip_factor" value="$(arg slip_factor)"/>
    <param name="odom_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
  </node>
</launch>
