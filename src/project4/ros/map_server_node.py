"""map_server: serve a map_server map (YAML + PGM/PNG) as a latched /map, /map_metadata and static_map.

Command line as ROS map_server: `map_server MAP.yaml` (or the `~yaml_filename` parameter when no file is
given). Parameters: `~frame_id` (default "map"). A bad map stops the node with one line naming the file,
the field and the value, and exit status 1.
"""
import sys

import rospy
from nav_msgs.msg import MapMetaData, OccupancyGrid
from nav_msgs.srv import GetMap, GetMapResponse

from project4.maps import MapError, MapServerConfig, load_map
from project4.ros.conversions import occupancy_map_to_msg
from project4.ros.interface import NodeInterface, Topic
from project4.ros.params import load_config_or_exit


INTERFACE = NodeInterface(
    executable='map_server',
    summary="Serves a map_server map (YAML + PGM/PNG) with ROS map_server's command line, topics and service.",
    usage='rosrun project4 map_server maps/mymap.yaml',
    config=MapServerConfig,
    publishes=(Topic('map', 'nav_msgs/OccupancyGrid', 'latched: the map'),
               Topic('map_metadata', 'nav_msgs/MapMetaData', 'latched: its metadata')),
    services=(Topic('static_map', 'nav_msgs/GetMap', 'the map'),),
)


class MapServerNode:
    """Publishes one OccupancyMap, latched, and answers static_map with it."""

    def __init__(self, occupancy_map, config):
        self.config = config
        self.msg = occupancy_map_to_msg(occupancy_map, frame_id=config.frame_id, stamp=rospy.Time.now())
        self.map_pub = rospy.Publisher('map', OccupancyGrid, queue_size=1, latch=True)
        self.meta_pub = rospy.Publisher('map_metadata', MapMetaData, queue_size=1, latch=True)
        self.service = rospy.Service('static_map', GetMap, self.handle_get_map)
        self.meta_pub.publish(self.msg.info)
        self.map_pub.publish(self.msg)

    def handle_get_map(self, _request):
        return GetMapResponse(map=self.msg)


def _fail(message):
    sys.stderr.write(f'map_server: {message}\n')
    sys.exit(1)


def main(argv=None):
    args = rospy.myargv(sys.argv if argv is None else argv)[1:]
    if len(args) > 1:
        _fail(f'expected one map YAML on the command line, got {len(args)} arguments: {" ".join(args)}')
    occupancy_map = None
    if args:  # load before contacting the master, so a bad file fails at once
        try:
            occupancy_map = load_map(args[0])
        except MapError as e:
            _fail(str(e))
    rospy.init_node('map_server')
    config = load_config_or_exit(MapServerConfig)
    if occupancy_map is None:
        if not config.yaml_filename:
            _fail('no map given: usage `map_server MAP.yaml` or set ~yaml_filename')
        try:
            occupancy_map = load_map(config.yaml_filename)
        except MapError as e:
            rospy.logfatal(str(e))
            _fail(str(e))
    MapServerNode(occupancy_map, config)
    rospy.loginfo('map_server: %d x %d map at %.3f m/cell, frame %s', occupancy_map.width, occupancy_map.height,
                  occupancy_map.resolution, config.frame_id)
    rospy.spin()
