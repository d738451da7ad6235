<launch>
  <!-- odometry: dead reckoning from /wheel_encoders (+ /imu) -> /odom and tf odom -> base_link.
       An alternative odom source to the scan matcher: run only one of them with publish_tf true. -->
  <arg name="use_imu" default="false" doc="heading from the gyro yaw rate"/>
  <arg name="publish_tf" default="true" doc="broadcast tf odom -> base_link"/>
  <arg name="slip_factor" default="1.0" doc="c in dtheta = (ds_r - ds_l) / (c B)"/>
  <node pkg="project4" type="odometry" name="odometry" output="screen">
    <rosparam command="load" file="$(find project4)/config/odometry.yaml"/>
    <param name="use_imu" value="$(arg use_imu)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="slip_factor" value="$(arg slip_factor)"/>
  </node>
</launch>
