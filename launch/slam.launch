<launch>
  <!-- Build a map of the track: simulator + odometry source + slam + the follow-the-gap explorer.
       The explorer drives ~laps laps and then ends the run (required); the slam node saves the map to
       $(arg save_as).pgm/.yaml on shutdown (project4.maps.save_map, atomic). The simulator runs without its
       map_server (it reads the true map's walls itself), so /map is the SLAM map. align:=true (default): the
       odom frame starts at the start pose (x, y, yaw) of the map frame, so the SLAM map lines up with the
       world's map and a saved map serves launch/project4.launch as is; align:=false keeps slam_gmapping's
       convention (map frame = odom frame at the first scan). Topics are in the launch's namespace and
       frame_prefix prefixes every tf frame, as in project4.launch. -->
  <arg name="map" default="$(find project4)/maps/mymap.yaml" doc="world the simulator drives in"/>
  <arg name="x" default="-3.5"/>
  <arg name="y" default="12.0"/>
  <arg name="yaw" default="0.0"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="gui" default="false"/>
  <arg name="odom" default="scan_matcher" doc="odometry source: scan_matcher | wheel"/>
  <arg name="laps" default="1" doc="explorer laps before the run ends (0: drive until stopped)"/>
  <arg name="speed" default="2.0" doc="explorer top speed [m/s]"/>
  <arg name="save_as" default="$(env HOME)/slam_map" doc="map basename saved at the end ('' = none)"/>
  <arg name="random_seed" default="-1"/>
  <arg name="align" default="true" doc="SLAM map frame = the frame of the start pose x, y, yaw"/>
  <arg name="ground" default="false" doc="ground detection + ground map (ground_detection, ground_mapper; turns the camera on)"/>
  <arg name="camera" default="$(arg ground)" doc="the simulator's depth camera"/>
  <arg name="ground_save_as" default="$(env HOME)/ground_map" doc="ground map basename saved at the end (.png + .yaml; '' = none)"/>
  <arg name="publish_clock" default="true" doc="the simulator publishes /clock (false: it follows another stack's /clock)"/>
  <arg name="frame_prefix" default="" doc="prefix of every tf frame of the stack (map, odom, base_link, laser, camera), e.g. car1/"/>

  <include file="$(find project4)/launch/simulator.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="map_server" value="false"/>
    <arg name="x" value="$(arg x)"/>
    <arg name="y" value="$(arg y)"/>
    <arg name="yaw" value="$(arg yaw)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="random_seed" value="$(arg random_seed)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>

  <include if="$(eval odom == 'scan_matcher')" file="$(find project4)/launch/laser_scan_matcher.launch">
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>
  <include if="$(eval odom == 'wheel')" file="$(find project4)/launch/odometry.launch">
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>

  <node pkg="project4" type="slam" name="slam" output="screen">
    <rosparam command="load" file="$(find project4)/config/slam.yaml"/>
    <param name="save_on_shutdown" value="$(arg save_as)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="use_initial_pose" value="$(arg align)"/>
    <param name="initial_pose_x" value="$(arg x)"/>
    <param name="initial_pose_y" value="$(arg y)"/>
    <param name="initial_pose_a" value="$(arg yaw)"/>
    <param name="map_frame" value="$(arg frame_prefix)map"/>
    <param name="odom_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
    <!-- odom:=scan_matcher: that odometry is right to ~0.1 % in distance and ~0.1 deg per turn on this track (it
         keeps its own IMU / constant-velocity prediction where its match is degenerate), far better than the
         wheel-odometry noise SlamConfig's defaults assume (srr 0.1 m/m ...): a tight motion prior, and the
         directions the SLAM match does not pin (along a corridor whose only features are its side walls)
         left to it (degeneracy_min_eigenvalue), else the map drifts along the corridors. -->
    <param if="$(eval odom == 'scan_matcher')" name="srr" value="0.01"/>
    <param if="$(eval odom == 'scan_matcher')" name="srt" value="0.02"/>
    <param if="$(eval odom == 'scan_matcher')" name="str" value="0.01"/>
    <param if="$(eval odom == 'scan_matcher')" name="stt" value="0.02"/>
    <param if="$(eval odom == 'scan_matcher')" name="degeneracy_min_eigenvalue" value="10.0"/>
  </node>

  <node pkg="project4" type="explorer" name="explorer" output="screen" required="true">
    <param name="laps" value="$(arg laps)"/>
    <param name="max_speed" value="$(arg speed)"/>
    <param name="wait_for_frame" value="$(arg frame_prefix)map"/>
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
