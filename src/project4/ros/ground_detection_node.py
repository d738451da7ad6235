"""ground_detection: the ground pixels of a depth camera, the floor plane and an obstacle scan.

Subscribes camera/depth/image_raw (32FC1 [m] or 16UC1 [mm]; with ~depth_format kinect_disparity, 16UC1 raw
Kinect v1 disparities), camera/color/camera_info (the depth image's intrinsics: depth registered to colour)
and, for the overlay, camera/color/image_raw (rgb8/bgr8). The camera's mount base_link -> the depth image's
frame is read from tf once (~use_tf_mount; until it is there, and without it, the ~camera_* mount).

Publishes, stamped and framed as the depth image:
- ground_detection/mask (mono8: 255 ground, 0 not);
- ground_detection/plane (std_msgs/Float32MultiArray, PLANE_LAYOUT: the plane a x + b y + c z + d = 0 in the
  optical frame, (a, b, c) the unit normal towards the camera, d the camera's height; the camera height [m],
  pitch and roll [rad] it implies; the inlier share; fitted: 1 if fitted, 0 if the prior plane stands);
- ground_detection/scan (sensor_msgs/LaserScan in ~base_frame: the nearest obstacle point per angle between
  ~scan_min_height and ~scan_max_height above the floor);
- ground_detection/overlay (rgb8: the ground tinted green over the colour image), when subscribed.
Parameters: project4.perception.config.GroundDetectionConfig. Bad input (no CameraInfo yet, a size that
differs from it, an unknown encoding, no valid depth) is skipped with a throttled warning.
"""
import threading

import numpy as np
import rospy
import tf2_ros
from sensor_msgs.msg import CameraInfo, Image, LaserScan
from std_msgs.msg import Float32MultiArray, MultiArrayDimension

from project4.perception.config import GroundDetectionConfig
from project4.perception.depth_to_scan import DepthToScan
from project4.perception.ground_detection import GroundDetector, configured_mount, mount_prior
from project4.perception.kinect import disparity_to_depth
from project4.ros.camera_conversions import array_to_image, camera_from_info, depth_image_metres, image_to_array
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.throttle import ThrottledLog
from project4.ros.tf_lookup import lookup_matrix

PLANE_LAYOUT = ('a', 'b', 'c', 'd', 'height', 'pitch', 'roll', 'inlier_share', 'fitted')

INTERFACE = NodeInterface(
    executable='ground_detection',
    summary='The ground pixels of a depth camera (surface normals and a robust floor-plane fit), the floor plane '
            'and the obstacles above it as a laser scan.',
    usage='rosrun project4 ground_detection',
    config=GroundDetectionConfig,
    subscribes=(
        Topic('camera/depth/image_raw', 'sensor_msgs/Image', 'depth: 32FC1 [m] or 16UC1 [mm] (or raw Kinect '
              'disparities with ~depth_format kinect_disparity)'),
        Topic('camera/color/image_raw', 'sensor_msgs/Image', 'colour (rgb8 or bgr8), for the overlay'),
        Topic('camera/color/camera_info', 'sensor_msgs/CameraInfo', "the depth image's intrinsics (depth "
              'registered to colour)'),
    ),
    publishes=(
        Topic('ground_detection/mask', 'sensor_msgs/Image', 'mono8, 255 where ground; stamped and framed as the '
              'depth image'),
        Topic('ground_detection/plane', 'std_msgs/Float32MultiArray', 'the floor plane in the optical frame, the '
              'camera height, pitch and roll it implies, the inlier share and whether it was fitted (PLANE_LAYOUT)'),
        Topic('ground_detection/scan', 'sensor_msgs/LaserScan', 'the nearest obstacle above the floor per angle, '
              'in ~base_frame'),
        Topic('ground_detection/overlay', 'sensor_msgs/Image', 'rgb8: the ground tinted over the colour image',
              when='~publish_overlay'),
    ),
    tf_needs=(Transform('~base_frame', 'the depth image frame', 'the camera mount, read once (~use_tf_mount)'),),
)
OVERLAY_TINT = np.array([0, 255, 0], np.float32)


def depth_from_message(msg, depth_format):
    """(H, W) float32 depth [m] of a depth Image (NaN = no reading); ValueError for an encoding that does not
    fit `depth_format`."""
    if depth_format == 'kinect_disparity':
        if msg.encoding != '16UC1':
            raise ValueError(f'kinect_disparity needs a 16UC1 image, got {msg.encoding!r}')
        return disparity_to_depth(image_to_array(msg)).astype(np.float32)
    return depth_image_metres(msg)


def plane_message(result):
    """std_msgs/Float32MultiArray of a GroundResult in PLANE_LAYOUT."""
    msg = Float32MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=','.join(PLANE_LAYOUT), size=len(PLANE_LAYOUT), stride=1)]
    msg.data = [float(v) for v in result.plane.coefficients()] + [
        result.height, result.pitch, result.roll, result.inlier_share, 0.0 if result.status else 1.0]
    return msg


def scan_message(scan, header, frame_id):
    msg = LaserScan()
    msg.header.stamp = header.stamp
    msg.header.frame_id = frame_id
    msg.angle_min = scan.angle_min
    msg.angle_increment = scan.angle_increment
    msg.angle_max = scan.angle_min + scan.angle_increment * (len(scan.ranges) - 1)
    msg.range_min, msg.range_max = scan.range_min, scan.range_max
    msg.ranges = scan.ranges.astype(np.float32).tolist()
    return msg


def overlay(rgb, mask):
    """(H, W, 3) uint8: the colour image with the ground pixels tinted half green."""
    out = rgb.copy()
    out[mask] = (0.5 * rgb[mask] + 0.5 * OVERLAY_TINT).astype(np.uint8)
    return out


class GroundDetectionNode:
    def __init__(self, config: GroundDetectionConfig):
        self.config = config
        self.lock = threading.Lock()   # the camera model and the scan builder, shared by the callbacks
        seed = None if config.random_seed < 0 else config.random_seed
        self.rng = np.random.default_rng(seed)
        self.warn = ThrottledLog('ground_detection', config.warn_period)
        self.info = None
        self.detector = None
        self.mount = None            # 4x4 base_link <- optical, once read from tf
        self.mount_tries = 0
        self.to_scan = None
        self.color = None
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.mask_pub = rospy.Publisher('ground_detection/mask', Image, queue_size=2)
        self.plane_pub = rospy.Publisher('ground_detection/plane', Float32MultiArray, queue_size=2)
        self.scan_pub = rospy.Publisher('ground_detection/scan', LaserScan, queue_size=2)
        self.overlay_pub = (rospy.Publisher('ground_detection/overlay', Image, queue_size=2)
                            if config.publish_overlay else None)
        rospy.Subscriber('camera/color/camera_info', CameraInfo, self.on_info, queue_size=2)
        rospy.Subscriber('camera/color/image_raw', Image, self.on_color, queue_size=2, buff_size=2 ** 22)
        rospy.Subscriber('camera/depth/image_raw', Image, self.on_depth, queue_size=2, buff_size=2 ** 22)

    def on_info(self, msg):
        with self.lock:     # CameraInfo and depth arrive on threads of their own
            self._on_info(msg)

    def _on_info(self, msg):
        if self.info is not None and (msg.width, msg.height, tuple(msg.K)) == self.info:
            return
        try:
            camera = camera_from_info(msg)
        except ValueError as e:
            self.warn(f'CameraInfo refused: {e}', 'info')
            return
        self.info = (msg.width, msg.height, tuple(msg.K))
        self.detector = GroundDetector(self.config, camera, self.rng)
        self.to_scan = None

    def on_color(self, msg):
        if self.overlay_pub is not None and self.overlay_pub.get_num_connections() > 0:
            self.color = msg

    def base_from_optical(self, frame_id):
        """4x4 base_link <- `frame_id` from tf (looked up until found, then kept), or None (warned)."""
        cfg = self.config
        if self.mount is not None:
            return self.mount
        if cfg.use_tf_mount and frame_id:
            timeout = cfg.tf_timeout if self.mount_tries == 0 else 0.0
            self.mount_tries += 1
            mount, error = lookup_matrix(self.tf_buffer, cfg.base_frame, frame_id, timeout)
            if mount is not None:
                self.mount = mount
                self.to_scan = None
                rospy.loginfo('ground_detection: camera mount %s -> %s from tf: height %.3f m', cfg.base_frame,
                              frame_id, mount[2, 3])
                return mount
            self.warn(f'no tf {cfg.base_frame} -> {frame_id} ({error}): using the configured camera_* mount',
                      'tf')
        return None

    def on_depth(self, msg):
        with self.lock:
            self._on_depth(msg)

    def _on_depth(self, msg):
        cfg = self.config
        if self.detector is None:
            self.warn('no CameraInfo yet: depth image skipped', 'no_info')
            return
        cam = self.detector.camera
        if (msg.width, msg.height) != (cam.width, cam.height):
            self.warn(f'depth image {msg.width}x{msg.height} differs from CameraInfo {cam.width}x{cam.height}: '
                      'skipped', 'size')
            return
        try:
            depth = depth_from_message(msg, cfg.depth_format)
        except ValueError as e:
            self.warn(f'depth image refused: {e}', 'encoding')
            return
        mount = self.base_from_optical(msg.header.frame_id)
        prior = mount_prior(cfg, mount)
        result = self.detector.detect(depth, prior)
        if result.n_valid < cfg.min_plane_points:
            self.warn(f'{result.n_valid} valid depth pixels: frame skipped', 'no_depth')
            return
        if result.status:
            self.warn(f'floor plane not fitted ({result.status}): the prior plane stands', 'status')
        header = msg.header
        self.mask_pub.publish(array_to_image(result.mask.astype(np.uint8) * np.uint8(255), 'mono8',
                                             header.stamp, header.frame_id))
        self.plane_pub.publish(plane_message(result))
        if self.to_scan is None:
            base = mount if mount is not None else configured_mount(cfg)
            self.to_scan = DepthToScan(cam, base, cfg.scan_angle_increment, cfg.scan_range_min,
                                       cfg.scan_range_max, cfg.scan_min_height, cfg.scan_max_height)
        scan = self.to_scan.scan(result.points, result.heights, result.mask)
        self.scan_pub.publish(scan_message(scan, header, cfg.base_frame))
        self.publish_overlay(result.mask, header)

    def publish_overlay(self, mask, header):
        if self.overlay_pub is None or self.color is None or self.overlay_pub.get_num_connections() == 0:
            return
        color, self.color = self.color, None
        try:
            rgb = image_to_array(color)
        except ValueError as e:
            self.warn(f'colour image refused: {e}', 'color')
            return
        if rgb.ndim != 3 or rgb.shape[:2] != mask.shape:
            self.warn(f'colour image {color.width}x{color.height} ({color.encoding}) does not match the depth '
                      'image: no overlay', 'color_size')
            return
        if color.encoding == 'bgr8':
            rgb = rgb[..., ::-1]
        self.overlay_pub.publish(array_to_image(overlay(rgb, mask), 'rgb8', header.stamp, header.frame_id))


def main():
    rospy.init_node('ground_detection')
    config = load_config_or_exit(GroundDetectionConfig)
    GroundDetectionNode(config)
    rospy.loginfo('ground_detection: max_ground_angle %.3f rad, max_ground_height %.3f m, depth_format %s',
                  config.max_ground_angle, config.max_ground_height, config.depth_format)
    rospy.spin()
