"""slam: particle-filter SLAM (project4.mapping.slam) with slam_gmapping's interface.

Subscribes
  scan (sensor_msgs/LaserScan); tf ~odom_frame -> ~base_frame at the scan's time, ~base_frame -> scan frame.
Publishes
  map (nav_msgs/OccupancyGrid, latched) and map_metadata (nav_msgs/MapMetaData, latched), at most every
  ~map_update_interval seconds after the filter updated; tf ~map_frame -> ~odom_frame every
  ~transform_publish_period; ~trajectory (nav_msgs/Path: the best particle's pose at each update, in
  ~map_frame) with each map; ~entropy-like diagnostics are not published.
Services
  dynamic_map (nav_msgs/GetMap): the current map.
Parameters: project4.mapping.slam_config.SlamConfig, slam_gmapping's names (`~str` included), plus
  ~save_on_shutdown (map basename written with project4.maps.save_map when the node stops; '' = none),
  ~use_initial_pose, ~initial_pose_x/y/a (the pose [m, m, rad] of the odom frame in the map frame, i.e.
  where the car was when odometry started; default off: slam_gmapping's map frame = the odom frame at the
  first scan).
Bad input: a scan that cannot be used (NaN odometry or angles, no usable range interval, time a little
backwards, an odometry jump beyond ~max_odom_step) is skipped with a throttled warning; time more than
TIME_JUMP_BACK (1 s) backwards (a bag looping) clears the tf buffer and starts a new map with the next scan.
"""
import threading

import numpy as np
import rospy
import tf2_ros
from nav_msgs.msg import MapMetaData, OccupancyGrid, Path
from nav_msgs.srv import GetMap, GetMapResponse
from std_msgs.msg import Header

from project4.geometry import compose
from project4.maps import save_map
from project4.mapping.slam import ParticleSlam, SlamInputError, SlamOdomJump, SlamTimeJump
from project4.mapping.slam_config import SLAM_PARAM_ALIASES, SlamConfig
from project4.ros.conversions import array_to_transform, map_metadata, occupancy_map_to_msg, scan_from_msg
from project4.ros.fast_messages import GridMessage, NumpyLaserScan, PlanarPath
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.sim_clock import use_lean_clock
from project4.ros.tf_lookup import TfListener, lookup_mount

WARN_PERIOD = 5.0   # [s] between repeats of one warning
TF_TIMEOUT = 1.0    # [s] to wait for odom -> base at a scan's time (the odometry may lag under load)
SCAN_QUEUE = 20     # scans kept when the node falls behind (0.5 s at 40 Hz; older ones are dropped)
SCAN_READ_SIZE = 2 ** 16   # [bytes] per socket read of the scan topic


INTERFACE = NodeInterface(
    executable='slam',
    summary="Rao-Blackwellized particle-filter SLAM (project4.mapping.slam) with slam_gmapping's parameters and "
            "topics.",
    usage='rosrun project4 slam',
    config=SlamConfig,
    aliases=SLAM_PARAM_ALIASES,
    subscribes=(Topic('scan', 'sensor_msgs/LaserScan', 'the laser scans'),),
    publishes=(
        Topic('map', 'nav_msgs/OccupancyGrid', 'latched: the best particle\'s map, at most every ~map_update_interval s'),
        Topic('map_metadata', 'nav_msgs/MapMetaData', 'latched: its metadata'),
        Topic('~trajectory', 'nav_msgs/Path', "latched: the best particle's poses, with each map"),
    ),
    services=(Topic('dynamic_map', 'nav_msgs/GetMap', 'the current map'),),
    tf_broadcasts=(Transform('~map_frame', '~odom_frame', 'the correction of the odometry, every '
                             '~transform_publish_period s'),),
    tf_needs=(Transform('~odom_frame', '~base_frame', "the odometry at each scan's stamp"),
              Transform('~base_frame', 'the scan frame', 'where the laser is mounted')),
)


class SlamNode:
    """Wires scans and tf to a ParticleSlam and publishes map, map -> odom and the trajectory."""

    def __init__(self, config):
        self.config = config
        self.odom_in_map = config.odom_in_map()
        seed = None if config.random_seed < 0 else config.random_seed
        self.rng = np.random.default_rng(seed)
        self.slam = None                   # built at the first scan, when the laser offset is known
        self.laser_upside_down = False
        self.lock = threading.Lock()
        self.tf_lock = threading.Lock()    # publish_tf runs from the timer and from the scan callback
        self.scan_count = 0
        self.last_map_time = None
        self.map_msg = None
        self.map_to_odom = np.zeros(3)
        self.last_tf_stamp = None
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        self.tf_listener = TfListener(self.tf_buffer, ignore_own=True)   # its map -> odom is never looked up
        self.tf_broadcaster = tf2_ros.TransformBroadcaster()
        self.map_pub = rospy.Publisher('map', OccupancyGrid, queue_size=1, latch=True)
        self.meta_pub = rospy.Publisher('map_metadata', MapMetaData, queue_size=1, latch=True)
        self.path_pub = rospy.Publisher('~trajectory', Path, queue_size=1, latch=True)
        self.service = rospy.Service('dynamic_map', GetMap, self.on_get_map)
        # ranges as a float32 array (np.frombuffer), not a tuple of Python floats; a queue of scans (slam_gmapping's
        # tf message filter holds 5) so that a slow update delays the next scans instead of dropping them;
        # buff_size: bytes per socket read (allocated for every read)
        self.scan_sub = rospy.Subscriber('scan', NumpyLaserScan, self.on_scan, queue_size=SCAN_QUEUE,
                                         buff_size=SCAN_READ_SIZE)
        self.tf_timer = (rospy.Timer(rospy.Duration(config.transform_publish_period), self.publish_tf)
                         if config.transform_publish_period > 0 else None)

    def lookup(self, target, source, stamp):
        pose, error = self.tf_listener.wait_pose(target, source, stamp, TF_TIMEOUT)
        if pose is None:
            rospy.logwarn_throttle(WARN_PERIOD, f'slam: no tf {target} -> {source}: {error}')
        return pose

    def on_scan(self, msg):
        c = self.config
        self.scan_count += 1
        if (self.scan_count - 1) % c.throttle_scans:
            return
        try:
            scan = scan_from_msg(msg)
        except ValueError as e:
            rospy.logwarn_throttle(WARN_PERIOD, f'slam: scan ignored: {e}')
            return
        if scan.ranges.size == 0:
            rospy.logwarn_throttle(WARN_PERIOD, 'slam: empty scan ignored')
            return
        if self.slam is None:
            laser, self.laser_upside_down, error = lookup_mount(self.tf_buffer, c.base_frame, msg.header.frame_id,
                                                                TF_TIMEOUT)
            if laser is None:
                rospy.logwarn_throttle(WARN_PERIOD, f'slam: no tf {c.base_frame} -> {msg.header.frame_id}: {error}')
                return
        if self.laser_upside_down:
            scan = scan.upright()
        odom = self.lookup(c.odom_frame, c.base_frame, msg.header.stamp)
        if odom is None:
            return
        if self.slam is None:
            initial = None if self.odom_in_map is None else compose(self.odom_in_map, odom)
            self.slam = ParticleSlam(c, laser, self.rng, initial_pose=initial)
            rospy.loginfo(f'slam: laser at {np.round(laser, 3).tolist()} in {c.base_frame}; {c.particles} '
                          f'particles; first pose {np.round(initial, 3).tolist() if initial is not None else "odom"}')
        with self.lock:
            try:
                updated = self.slam.process_scan(odom, scan)
            except SlamTimeJump as e:
                # a new timeline (a bag looping): the scans to come are another run, so mapping starts again
                rospy.logwarn(f'slam: {e}; starting a new map (tf buffer cleared)')
                self.tf_buffer.clear()
                with self.tf_lock:
                    self.slam, self.map_to_odom, self.last_tf_stamp = None, np.zeros(3), None
                self.last_map_time = None
                return
            except SlamOdomJump as e:
                # the filter took the new odometry origin: map -> odom changes with it at once
                rospy.logwarn_throttle(WARN_PERIOD, f'slam: {e}')
                updated = True
            except SlamInputError as e:
                rospy.logwarn_throttle(WARN_PERIOD, f'slam: scan ignored: {e}')
                return
            self.map_to_odom = self.slam.map_to_odom()
        if updated:
            self.publish_tf()
            now = msg.header.stamp.to_sec()        # scan time, as slam_gmapping
            if self.last_map_time is None or now - self.last_map_time >= c.map_update_interval:
                self.last_map_time = now
                self.publish_map(msg.header.stamp)

    def publish_map(self, stamp):
        with self.lock:
            occupancy = self.slam.occupancy_map()
            stamps, poses = self.slam.trajectory()
        # the cells and the trajectory written from their arrays (byte for byte rospy's messages), not as a
        # Python int per cell and a PoseStamped per pose
        info = map_metadata(occupancy, stamp)
        header = Header(0, stamp, self.config.map_frame)
        self.map_msg = GridMessage(header, info, occupancy.data)
        self.map_pub.publish(self.map_msg)
        self.meta_pub.publish(info)
        self.path_pub.publish(PlanarPath(self.config.map_frame, stamp, stamps, poses))

    def publish_tf(self, _event=None):
        if self.slam is None:
            return
        c = self.config
        stamp = rospy.Time.now() + rospy.Duration(c.transform_publish_period)
        with self.tf_lock:
            if self.slam is None:
                return
            if self.last_tf_stamp is not None and stamp <= self.last_tf_stamp:
                return                     # (sim) time has not moved: tf2 would drop a repeated stamp
            self.last_tf_stamp = stamp
            self.tf_broadcaster.sendTransform(array_to_transform(self.map_to_odom, c.map_frame, c.odom_frame,
                                                                 stamp))

    def on_get_map(self, _req):
        with self.lock:     # (a time jump back resets self.slam under this lock)
            occupancy = None if self.slam is None else self.slam.occupancy_map()
        if occupancy is None:
            rospy.logwarn_throttle(WARN_PERIOD, 'slam: dynamic_map requested before the first scan')
            return GetMapResponse()
        return GetMapResponse(occupancy_map_to_msg(occupancy, self.config.map_frame, rospy.Time.now()))

    def save(self):
        """Write the map to ~save_on_shutdown (if set)."""
        if not self.config.save_on_shutdown:
            return
        with self.lock:
            if self.slam is None:
                return
            occupancy = self.slam.occupancy_map()
            updates = getattr(self.slam, 'updates', None)
        try:
            path = save_map(occupancy, self.config.save_on_shutdown)
        except OSError as e:
            rospy.logerr(f'slam: cannot save the map to {self.config.save_on_shutdown}: {e}')
            return
        rospy.loginfo(f'slam: {occupancy.width} x {occupancy.height} map ({updates} updates) saved to {path}')


def main():
    use_lean_clock()
    rospy.init_node('slam')
    config = load_config_or_exit(SlamConfig, aliases=SLAM_PARAM_ALIASES)
    node = SlamNode(config)
    rospy.on_shutdown(node.save)
    rospy.spin()
