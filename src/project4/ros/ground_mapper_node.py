"""ground_mapper: the floor's colour laid into the map's grid from the depth camera's ground pixels.

Parameters: project4.mapping.ground_map.GroundMapConfig (private namespace).
Subscribes: map (nav_msgs/OccupancyGrid, the grid: resolution, origin and size; a later map of another
geometry takes the colours over where the cells line up), camera/depth/image_raw (32FC1 [m] or 16UC1 [mm]),
camera/color/image_raw (rgb8 or bgr8, registered to the depth), camera/color/camera_info, and ~mask_topic
(mono8, ground_detection/mask by default: ground_value = ground, same size and stamp as the depth image).
Depth, colour and mask are matched by their exact stamp (message_filters.TimeSynchronizer); tf map_frame <-
the images' frame is looked up at that stamp (so the map follows AMCL's or SLAM's pose).
Publishes (latched, every ~publish_period): ground_map (nav_msgs/OccupancyGrid, free where ground was seen,
unknown elsewhere) and ground_map/image (sensor_msgs/Image rgb8, the mean colour per cell, the map's top row
first like the saved PNG; black where nothing was seen).
Service ~save (std_srvs/Trigger): write ~save_on_shutdown now. On shutdown the map is written to
~save_on_shutdown (.png + .yaml, atomic) when set.
"""
import threading

import message_filters
import numpy as np
import rospy
import tf2_ros
from nav_msgs.msg import OccupancyGrid
from sensor_msgs.msg import CameraInfo, Image
from std_srvs.srv import Trigger, TriggerResponse

from project4.mapping.ground_map import GroundMap, GroundMapConfig
from project4.ros.camera_conversions import (array_to_image, camera_from_info, depth_image_metres,
                                             image_to_array, transform_to_matrix)
from project4.ros.conversions import msg_to_occupancy_map, occupancy_map_to_msg
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.throttle import ThrottledLog

WARN_PERIOD = 5.0  # [s]



INTERFACE = NodeInterface(
    executable='ground_mapper',
    summary="The ground pixels of every depth frame laid into a colour grid of the map's resolution and origin "
            '(a running mean weighted by viewing distance), and its coverage as an OccupancyGrid.',
    usage='rosrun project4 ground_mapper',
    config=GroundMapConfig,
    subscribes=(
        Topic('map', 'nav_msgs/OccupancyGrid', "the occupancy map: the grid's resolution and origin"),
        Topic('camera/color/camera_info', 'sensor_msgs/CameraInfo', 'the intrinsics'),
        Topic('camera/depth/image_raw', 'sensor_msgs/Image', 'depth [m], matched by stamp with the colour and mask'),
        Topic('camera/color/image_raw', 'sensor_msgs/Image', 'colour (rgb8 or bgr8)'),
        Topic('ground_detection/mask', 'sensor_msgs/Image', 'mono8 ground mask (255 = ground)', param='mask_topic'),
    ),
    publishes=(
        Topic('ground_map', 'nav_msgs/OccupancyGrid', 'latched: free where ground was seen, unknown elsewhere'),
        Topic('ground_map/image', 'sensor_msgs/Image', 'latched: the colour grid (rgb8, row 0 at the top)'),
    ),
    services=(Topic('~save', 'std_srvs/Trigger', 'write ~save_on_shutdown now (.png + .yaml, atomic)'),),
    tf_needs=(Transform('~map_frame', 'the depth image frame', "the camera's pose at each frame's stamp"),),
)


class GroundMapperNode:
    def __init__(self, config: GroundMapConfig):
        self.config = config
        self.warn = ThrottledLog('ground_mapper', WARN_PERIOD)
        self.lock = threading.Lock()
        self.ground = None
        self.camera = None
        self.laid_frames = 0
        self.tf_buffer = tf2_ros.Buffer(rospy.Duration(30.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.grid_pub = rospy.Publisher('ground_map', OccupancyGrid, queue_size=1, latch=True)
        self.image_pub = rospy.Publisher('ground_map/image', Image, queue_size=1, latch=True)
        rospy.Subscriber('map', OccupancyGrid, self.on_map, queue_size=1)
        rospy.Subscriber('camera/color/camera_info', CameraInfo, self.on_info, queue_size=1)
        big = 2 ** 22  # [bytes] rospy's receive buffer: a whole image (its 64 KiB default drops old ones)
        subs = [message_filters.Subscriber('camera/depth/image_raw', Image, queue_size=5, buff_size=big),
                message_filters.Subscriber('camera/color/image_raw', Image, queue_size=5, buff_size=big),
                message_filters.Subscriber(config.mask_topic, Image, queue_size=5, buff_size=big)]
        self.sync = message_filters.TimeSynchronizer(subs, 10)
        self.sync.registerCallback(self.on_frame)
        rospy.Service('~save', Trigger, self.on_save)
        self.timer = rospy.Timer(rospy.Duration(config.publish_period), self.publish)

    def on_map(self, msg):
        try:
            grid = msg_to_occupancy_map(msg)
        except ValueError as e:
            self.warn(f'bad map ignored: {e}', 'map')
            return
        with self.lock:
            if self.ground is None:
                self.ground = GroundMap.like(grid, self.config)
                rospy.loginfo(f'ground_mapper: {grid.width} x {grid.height} cells of {grid.resolution} m')
            elif not self.ground.same_grid(grid):
                self.ground = self.ground.regrid(grid)

    def on_info(self, msg):
        try:
            self.camera = camera_from_info(msg)
        except ValueError as e:
            self.warn(f'bad camera_info ignored: {e}', 'info')

    def on_frame(self, depth_msg, color_msg, mask_msg):
        camera, c = self.camera, self.config
        if self.ground is None or camera is None:
            self.warn('waiting for map and camera_info', 'waiting')
            return
        try:
            depth = depth_image_metres(depth_msg)
            rgb = image_to_array(color_msg)
            if color_msg.encoding == 'bgr8':
                rgb = rgb[..., ::-1]
            elif color_msg.encoding != 'rgb8':
                raise ValueError(f'colour encoding must be rgb8 or bgr8, got {color_msg.encoding!r}')
            mask = image_to_array(mask_msg)
            if mask.ndim != 2:
                raise ValueError(f'mask encoding must be mono8, got {mask_msg.encoding!r}')
        except ValueError as e:
            self.warn(f'frame dropped: {e}', 'decode')
            return
        frame = depth_msg.header.frame_id
        try:
            t = self.tf_buffer.lookup_transform(c.map_frame, frame, depth_msg.header.stamp,
                                                rospy.Duration(c.transform_timeout))
        except tf2_ros.TransformException as e:
            self.warn(f'no tf {c.map_frame} <- {frame} at the image stamp: {e}', 'tf')
            return
        try:
            map_from_optical = transform_to_matrix(t.transform)
            with self.lock:
                self.ground.add_frame(mask, rgb, depth, camera, map_from_optical)
                self.laid_frames += 1
        except ValueError as e:
            self.warn(f'frame dropped: {e}', 'frame')

    def publish(self, _event=None):
        with self.lock:
            if self.ground is None:
                return
            coverage = self.ground.coverage()
            colour = self.ground.colour()
        stamp = rospy.Time.now()
        self.grid_pub.publish(occupancy_map_to_msg(coverage, self.config.map_frame, stamp))
        self.image_pub.publish(array_to_image(np.flipud(colour), 'rgb8', stamp, self.config.map_frame))

    def save(self):
        """Write ~save_on_shutdown; returns (ok, text)."""
        basename = self.config.save_on_shutdown
        if not basename:
            return False, 'parameter save_on_shutdown is empty: nothing written'
        with self.lock:
            if self.ground is None:
                return False, 'no map received yet: nothing written'
            try:
                path = self.ground.save(basename)
            except (OSError, ValueError) as e:
                return False, f'cannot save the ground map to {basename}: {e}'
            seen = int(self.ground.seen.sum())
        return True, f'ground map ({seen} cells seen, {self.laid_frames} frames) saved to {path}'

    def on_save(self, _request):
        ok, text = self.save()
        (rospy.loginfo if ok else rospy.logerr)(f'ground_mapper: {text}')
        return TriggerResponse(success=ok, message=text)

    def on_shutdown(self):
        if self.config.save_on_shutdown:
            ok, text = self.save()
            (rospy.loginfo if ok else rospy.logerr)(f'ground_mapper: {text}')


def main():
    rospy.init_node('ground_mapper')
    config = load_config_or_exit(GroundMapConfig)
    node = GroundMapperNode(config)
    rospy.on_shutdown(node.on_shutdown)
    rospy.spin()
