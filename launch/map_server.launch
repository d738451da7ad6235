<launch>
  <!-- map_server: serves a map_server YAML (+ PGM/PNG) as latched /map, /map_metadata and the static_map service. -->
  <arg name="map" default="$(find project4)/maps/mymap.yaml" doc="map YAML to serve"/>
  <arg name="frame_id" default="map" doc="frame of the published map"/>
  <node pkg="project4" type="map_server" name="map_server" args="$(arg map)" output="screen" required="true">
    <param name="frame_id" value="$(arg frame_id)"/>
  </node>
</launch>
