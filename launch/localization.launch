<launch>
  <!-- Localization as the course's localization.launch: map_server + odometry + amcl (course parameters in
       config/localization.yaml), rviz with the particle cloud when gui:=true.
       odom:=scan_matcher (default) runs laser_scan_matcher for tf odom -> base_link; odom:=wheel runs the
       wheel-odometry node instead. Needs /scan and tf base_link -> laser (the simulator or the car). -->
  <arg name="map" default="$(find project4)/maps/mymap.yaml" doc="map YAML served to amcl"/>
  <arg name="initial_pose_x" default="-3.5" doc="[m] initial pose in the map frame"/>
  <arg name="initial_pose_y" default="12.0" doc="[m]"/>
  <arg name="initial_pose_a" default="0.0" doc="[rad]"/>
  <arg name="gui" default="false" doc="start rviz with the particle cloud"/>
  <arg name="odom" default="scan_matcher" doc="odometry source: scan_matcher | wheel"/>
  <arg name="random_seed" default="-1" doc="amcl's generator (-1 = from entropy)"/>
  <arg name="frame_prefix" default="" doc="prefix of the tf frames map, odom and base_link, e.g. car1/"/>

  <include file="$(find project4)/launch/map_server.launch">
    <arg name="map" value="$(arg map)"/>
    <arg name="frame_id" value="$(arg frame_prefix)map"/>
  </include>

  <include if="$(eval odom == 'scan_matcher')" file="$(find project4)/launch/laser_scan_matcher.launch">
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
  </include>
  <node if="$(eval odom == 'wheel')" pkg="project4" type="odometry" name="odometry" output="screen">
    <rosparam command="load" file="$(find project4)/config/odometry.yaml"/>
    <param name="odom_frame" value="$(arg frame_prefix)odom"/>
    <param name="base_frame" value="$(arg frame_prefix)base_link"/>
  </node>

  <node pkg="project4" type="amcl" name="amcl" output="screen" respawn="true">
    <rosparam command="load" file="$(find project4)/config/localization.yaml"/>
    <param name="initial_pose_x" value="$(arg initial_pose_x)"/>
    <param name="initial_pose_y" value="$(arg initial_pose_y)"/>
    <param name="initial_pose_a" value="$(arg initial_pose_a)"/>
    <param name="random_seed" value="$(arg random_seed)"/>
    <param name="global_frame_id" value="$(arg frame_prefix)map"/>
    <param name="odom_frame_id" value="$(arg frame_prefix)odom"/>
    <param name="base_frame_id" value="$(arg frame_prefix)base_link"/>
  </node>

  <node if="$(arg gui)" pkg="rviz" type="rviz" name="rviz" args="-d $(find project4)/rviz/project4.rviz"/>
</launch>
