<launch>
  <!-- simulator: Box2D racecar world (the /clock source; it also publishes the static tf base_link -> laser
       from its laser_x/y/z parameters) + map_server.
       Topics (in the launch's namespace: /scan at the root, /car1/scan in <group ns="car1">): scan,
       wheel_encoders, imu, ground_truth/odom (evaluation only), ground_truth/path, simulator/collisions,
       simulator/footprint; with camera:=true the depth camera's images (camera/...); drive on
       vesc/high_level/ackermann_cmd_mux/input/nav_0; simulator/reset (std_srvs/Empty), simulator/teleport
       (geometry_msgs/Pose2D). A second stack on the same master: frame_prefix:=car2/ publish_clock:=false
       (it follows the first simulator's /clock). -->
  <arg name="map" default="$(find project4)/maps/mymap.yaml" doc="map_server YAML: walls and /map"/>
  <arg name="x" default="-3.5" doc="start x [m], map frame"/>
  <arg name="y" default="12.0" doc="start y [m]"/>
  <arg name="yaw" default="0.0" doc="start heading [rad]"/>
  <arg name="real_time_factor" default="1.0" doc="simulated / wall time; 0 = as fast as possible"/>
  <arg name="gui" default="false" doc="start rviz"/>
  <arg name="publish_odom_tf" default="false" doc="ideal tf odom -> base_link (when no odometry node runs)"/>
  <arg name="random_seed" default="-1" doc="-1 = from entropy"/>
  <arg name="sync_topic" default="" doc="lockstep: never run more than sync_lead ahead of this topic's stamps (several: separated by spaces; '' = off)"/>
  <arg name="publish_clock" default="true" doc="publish /clock (false: follow the /clock of another stack's simulator)"/>
  <arg name="frame_prefix" default="" doc="prefix of every tf frame (map, odom, base_link, laser, camera), e.g. car1/"/>
  <arg name="map_server" default="true" doc="also serve $(arg map) as /map (false: the caller serves /map)"/>
  <arg name="camera" default="false" doc="the depth camera: /camera/depth/image_raw, /camera/color/image_raw, camera_info, /ground_truth/camera/labels"/>

  <param name="/use_sim_time" value="true"/>

  <include if="$(arg map_server)" file="$(find project4)/launch/map_server.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="frame_id" value="$(arg frame_prefix)map"/>
  </include>

  <node pkg="project4" type="simulator" name="simulator" output="screen" required="true">
    <rosparam command="load" file="$(find project4)/config/simulator.yaml"/>
    <param name="map_file" value="$(arg map)"/>
    <param name="initial_pose_x" value="$(arg x)"/>
    <param name="initial_pose_y" value="$(arg y)"/>
    <param name="initial_pose_a" value="$(arg yaw)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
    <param name="publish_odom_tf" value="$(arg publish_odom_tf)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="sync_topic" value="$(arg sync_topic)"/>
    <param name="publish_camera" value="$(arg camera)"/>
    <param name="publish_clock" value="$(arg publish_clock)"/>
    <param name="map_frame" value="$(arg frame_prefix)map"/>
    <param name="odom_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
    <param name="laser_frame" value="$(arg frame_prefix)laser"/>
    <param name="camera_frame" value="$(arg frame_prefix)camera_link"/>
    <param name="optical_frame" value="$(arg frame_prefix)camera_optical"/>
  </node>

  <node if="$(arg gui)" pkg="rviz" type="rviz" name="rviz" args="-d $(find project4)/rviz/project4.rviz"/>
</launch>
