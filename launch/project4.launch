<launch>
  <!-- project4: the whole stack. Simulator (+ map_server, static tf), scan matcher (odom -> base_link), AMCL
       (map -> odom, /amcl_pose) and the main node slam_main (plans around the circuit, drives `laps` laps).
       Headless by default. localization:=fake replaces AMCL by test/rostest/nodes/fake_localization.py
       (ROS fake_localization's idea: amcl_pose from the simulator's ground truth) for wiring tests only.
       Every topic is in the launch's namespace (the course's /scan, /amcl_pose, /vesc/... at the root), so two
       stacks run side by side on one master, each included in a <group ns>: the second with
       frame_prefix:=car2/ publish_clock:=false (its simulator follows the first one's /clock) and the first
       with sync_topic:="odom /car2/odom" (the shared clock waits for both stacks' odometry);
       test/rostest/two_stacks.test does so. -->
  <arg name="map" default="$(find project4)/maps/mymap.yaml" doc="map_server YAML: /map (AMCL), planning"/>
  <arg name="world" default="$(arg map)" doc="map YAML of the simulator's walls (e.g. the true map under a SLAM map)"/>
  <arg name="x" default="-3.5" doc="start x [m], map frame"/>
  <arg name="y" default="12.0" doc="start y [m]"/>
  <arg name="yaw" default="0.0" doc="start heading [rad]"/>
  <arg name="laps" default="1" doc="laps to drive before stopping"/>
  <arg name="gui" default="false" doc="start rviz"/>
  <arg name="real_time_factor" default="1.0" doc="simulated / wall time; 0 = as fast as possible"/>
  <arg name="random_seed" default="-1" doc="-1 = from entropy (simulator, amcl and slam_main)"/>
  <arg name="sync_topic" default="odom" doc="the simulator waits for the odometry (scan matcher) on this topic (several: separated by spaces); '' = never"/>
  <arg name="publish_clock" default="true" doc="the simulator publishes /clock (false: it follows another stack's /clock)"/>
  <arg name="frame_prefix" default="" doc="prefix of every tf frame of the stack (map, odom, base_link, laser, camera), e.g. car1/"/>
  <arg name="localization" default="amcl" doc="amcl | fake (test stand-in from ground truth)"/>
  <arg name="amcl_respawn_delay" default="0.0" doc="[s] wait before amcl is started again when it died"/>
  <arg name="ground" default="false" doc="ground detection + ground map (ground_detection, ground_mapper; turns the camera on)"/>
  <arg name="camera" default="$(arg ground)" doc="the simulator's depth camera"/>
  <arg name="ground_save_as" default="" doc="ground map basename saved at the end (.png + .yaml; '' = none)"/>

  <include file="$(find project4)/launch/simulator.launch">
    <arg name="map" value="$(arg world)"/>
    <arg name="map_server" value="false"/>
    <arg name="x" value="$(arg x)"/>
    <arg name="y" value="$(arg y)"/>
    <arg name="yaw" value="$(arg yaw)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="random_seed" value="$(arg random_seed)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="sync_topic" value="$(arg sync_topic)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>

  <include file="$(find project4)/launch/map_server.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="frame_id" value="$(arg frame_prefix)map"/>
  </include>

  <include file="$(find project4)/launch/laser_scan_matcher.launch">
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>

  <!-- respawned when it dies: it starts again from the pose it saved (~save_pose_rate, ~initial_pose_*) -->
  <node if="$(eval localization == 'amcl')" pkg="project4" type="amcl" name="amcl" output="screen" respawn="true"
        respawn_delay="$(arg amcl_respawn_delay)">
    <rosparam command="load" file="$(find project4)/config/localization.yaml"/>
    <param name="initial_pose_x" value="$(arg x)"/>
    <param name="initial_pose_y" value="$(arg y)"/>
    <param name="initial_pose_a" value="$(arg yaw)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="global_frame_id" value="$(arg frame_prefix)map"/>
    <param name="odom_frame_id" value="$(arg frame_prefix)odom"/>
    <param name="base_frame_id" value="$(arg frame_prefix)base_link"/>
  </node>
  <node if="$(eval localization == 'fake')" pkg="project4" type="fake_localization.py" name="fake_localization"
        output="screen">
    <param name="global_frame_id" value="$(arg frame_prefix)map"/>
    <param name="odom_frame_id" value="$(arg frame_prefix)odom"/>
    <param name="base_frame_id" value="$(arg frame_prefix)base_link"/>
  </node>

  <node pkg="project4" type="slam_main" name="slam_main" output="screen">
    <rosparam command="load" file="$(find project4)/config/main.yaml"/>
    <param name="map_file" value="$(arg map)"/>
    <param name="start_x" value="$(arg x)"/>
    <param name="start_y" value="$(arg y)"/>
    <param name="start_yaw" value="$(arg yaw)"/>
    <param name="laps" value="$(arg laps)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="map_frame" value="$(arg frame_prefix)map"/>
    <param name="odom_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
  </node>

  <!-- ground:=true: ground pixels of the depth camera (ground_detection) laid into a colour grid of the map
       (ground_mapper: ground_map, ground_map/image; saved to ground_save_as .png/.yaml on shutdown) -->
  <node if="$(arg ground)" pkg="project4" type="ground_detection" name="ground_detection" output="screen">
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
  </node>
  <node if="$(arg ground)" pkg="project4" type="ground_mapper" name="ground_mapper" output="screen">
    <param name="save_on_shutdown" value="$(arg ground_save_as)"/>
    <param name="map_frame" value="$(arg frame_prefix)map"/>
  </node>
</launch>
