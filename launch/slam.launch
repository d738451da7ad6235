<launch>
  <!-- Build a map of the track: simulator + odometry source + slam + the follow-the-gap explorer.
       The explorer drives ~laps laps and then ends the run (required); the slam node saves the map to
       $(arg save_as).pgm/.yaml on shutdown (project4.maps.save_map, atomic). The simulator's own
       map_server (the true map, for its walls) is moved to /sim/map so /map is the SLAM map. -->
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

  <group>
    <remap from="map" to="/sim/map"/>
    <remap from="map_metadata" to="/sim/map_metadata"/>
    <remap from="static_map" to="/sim/static_map"/>
    <include file="$(find project4)/launch/simulator.launch">
      <arg name="map" value="$(arg map)"/>
      <arg name="x" value="$(arg x)"/>
      <arg name="y" value="$(arg y)"/>
      <arg name="yaw" value="$(arg yaw)"/>
      <arg name="real_time_factor" value="$(arg real_time_factor)"/>
      <arg name="gui" value="$(arg gui)"/>
      <arg name="random_seed" value="$(arg random_seed)"/>
    </include>
  </group>

  <include if="$(eval odom == 'scan_matcher')" file="$(find project4)/launch/laser_scan_matcher.launch"/>
  <include if="$(eval odom == 'wheel')" file="$(find project4)/launch/odometry.launch"/>

  <node pkg="project4" type="slam" name="slam" output="screen">
    <rosparam command="load" file="$(find project4)/config/slam.yaml"/>
    <param name="save_on_shutdown" value="$(arg save_as)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <remap from="scan" to="/scan"/>
  </node>

  <node pkg="project4" type="explorer" name="explorer" output="screen" required="true">
    <param name="laps" value="$(arg laps)"/>
    <param name="max_speed" value="$(arg speed)"/>
    <remap from="scan" to="/scan"/>
  </node>
</launch>
