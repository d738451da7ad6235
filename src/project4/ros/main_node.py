"""slam_main: the course's main node (plan around the circuit, then drive it), in Python.

Loop at ~rate (60 Hz). INIT loads ~map_file (the YAML the map server serves) and rotates it as the course does
(project4.planning.map_rotation); PATH_PLANNING runs set_waypoints, the RRT and the smoothing
(project4.planning.circuit); RUNNING follows the path (project4.control.mission); FINISH sends a stop and
stays stopped. The pose is amcl_pose (geometry_msgs/PoseWithCovarianceStamped) extrapolated to now with the tf
odom -> base_link (map -> odom from AMCL's pose and the odom pose at its stamp, composed with the latest
odom pose). The car drives only on a trusted pose (control.pose_trust): a stale amcl_pose (pose_timeout) or one
whose covariance is past max_pose_std_xy / max_pose_std_yaw stops it (before its start it waits), and meanwhile
the node calls amcl's request_nomotion_update every nomotion_update_period s. With obstacle_stop it also brakes
to a stop while the latest scan shows an obstacle on the path ahead within the stopping distance
(control.obstacle_stop), and while no usable scan came for scan_timeout s. Ground truth is never read.

Topics are relative names (the course's /amcl_pose, /vesc/... in the root namespace). Publishes:
vesc/high_level/ackermann_cmd_mux/input/nav_0 (ackermann_msgs/AckermannDriveStamped), waypoints
(visualization_msgs/MarkerArray), planned_path (nav_msgs/Path), rrt_tree (MarkerArray, ~publish_tree),
~state (std_msgs/String: INIT, PATH_PLANNING, RUNNING, FINISH; latched) and ~result (std_msgs/String, JSON
summary, latched, on FINISH: pose_stops, obstacle_stops and scan_stops count the stops). Parameters: project4.control.mission.MainConfig.
"""
import json
import threading

import numpy as np
import rospy
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Point, PoseStamped, PoseWithCovarianceStamped
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, String
from std_srvs.srv import Empty
from visualization_msgs.msg import Marker, MarkerArray

from project4.control.mission import RECONFIGURABLE, LapMission, MainConfig, PoseExtrapolator, State
from project4.control.obstacle_stop import scan_points
from project4.geometry import transform_points
from project4.control.pose_trust import pose_std, pose_trusted
from project4.laser_scan import LaserScan, scan_problem
from project4.maps import MapError, load_map
from project4.planning.map_rotation import RotatedMap
from project4.ros.conversions import array_to_pose, pose_to_array
from project4.ros.fast_messages import NumpyLaserScan
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.reconfigure import LiveConfig
from project4.ros.tf_lookup import lookup_mount, lookup_pose
from project4.ros.throttle import ThrottledLog

DRIVE_TOPIC = 'vesc/high_level/ackermann_cmd_mux/input/nav_0'
WARN_PERIOD = 2.0  # [s] between repeats of one kind of warning


INTERFACE = NodeInterface(
    executable='slam_main',
    summary="The course's main node: loads the map, plans a loop of waypoints with a car-like RRT, then drives "
            "the laps on AMCL's pose (states INIT, PATH_PLANNING, RUNNING, FINISH).",
    usage='rosrun project4 slam_main _map_file:=maps/mymap.yaml',
    config=MainConfig,
    subscribes=(Topic('amcl_pose', 'geometry_msgs/PoseWithCovarianceStamped', 'the pose, extrapolated to now '
                      'with the odometry'),
                Topic('scan', 'sensor_msgs/LaserScan', 'obstacles on the path ahead', when='~obstacle_stop'),),
    publishes=(
        Topic(DRIVE_TOPIC, 'ackermann_msgs/AckermannDriveStamped', 'drive commands at ~rate Hz'),
        Topic('~state', 'std_msgs/String', 'latched: INIT, PATH_PLANNING, RUNNING or FINISH'),
        Topic('~result', 'std_msgs/String', 'latched: a JSON summary of the run, on FINISH'),
        Topic('waypoints', 'visualization_msgs/MarkerArray', 'latched: the waypoint loop'),
        Topic('planned_path', 'nav_msgs/Path', 'latched: the smoothed closed path'),
        Topic('rrt_tree', 'visualization_msgs/MarkerArray', 'latched: the last RRT tree', when='~publish_tree'),
    ),
    service_calls=(Topic('request_nomotion_update', 'std_srvs/Empty', "amcl's update without motion, every "
                         '~nomotion_update_period s while stopped on an untrusted pose'),),
    tf_needs=(Transform('~odom_frame', '~base_frame', 'the odometry between AMCL poses'),
              Transform('~base_frame', 'the scan frame', 'where the laser is mounted', when='~obstacle_stop')),
    notes='dynamic_reconfigure (service `~set_parameters`, topics `~parameter_descriptions`, `~parameter_updates`): '
          + ', '.join(f'`{name}` [{lo}, {hi}]' for name, (lo, hi) in RECONFIGURABLE.items()) + '; a change applies '
          'from the next control tick on (the speed profile is computed again), the plan and the laps are kept.',
)


def path_msg(points, frame, stamp):
    """(M, 2) or (M, 3) -> nav_msgs/Path (heading from the point differences when not given)."""
    points = np.asarray(points, dtype=float)
    if points.shape[1] < 3:
        d = np.diff(np.vstack([points, points[-1:] + (points[-1:] - points[-2:-1])]), axis=0)
        points = np.column_stack([points, np.arctan2(d[:, 1], d[:, 0])])
    msg = Path()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    for p in points:
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose = array_to_pose(p)
        msg.poses.append(ps)
    return msg


def waypoint_markers(points, frame, stamp):
    """Waypoints (N, 3) -> MarkerArray: a sphere list plus a number per waypoint."""
    out = MarkerArray()
    spheres = Marker(type=Marker.SPHERE_LIST, action=Marker.ADD, ns='waypoints', id=0)
    spheres.header.frame_id, spheres.header.stamp = frame, stamp
    spheres.scale.x = spheres.scale.y = spheres.scale.z = 0.3
    spheres.color = ColorRGBA(1.0, 0.2, 0.2, 1.0)
    spheres.pose.orientation.w = 1.0
    spheres.points = [Point(float(p[0]), float(p[1]), 0.1) for p in points]
    out.markers.append(spheres)
    for k, p in enumerate(points[:-1]):
        text = Marker(type=Marker.TEXT_VIEW_FACING, action=Marker.ADD, ns='waypoint_ids', id=k, text=str(k))
        text.header = spheres.header
        text.pose.position = Point(float(p[0]), float(p[1]), 0.5)
        text.pose.orientation.w = 1.0
        text.scale.z = 0.4
        text.color = ColorRGBA(1.0, 1.0, 1.0, 1.0)
        out.markers.append(text)
    return out


def tree_markers(edges, frame, stamp):
    """Tree edges (n, 2, 2) -> MarkerArray with one LINE_LIST."""
    m = Marker(type=Marker.LINE_LIST, action=Marker.ADD, ns='rrt_tree', id=0)
    m.header.frame_id, m.header.stamp = frame, stamp
    m.scale.x = 0.02
    m.color = ColorRGBA(0.2, 0.6, 1.0, 0.8)
    m.pose.orientation.w = 1.0
    m.points = [Point(float(x), float(y), 0.05) for x, y in np.asarray(edges).reshape(-1, 2)]
    return MarkerArray(markers=[m])


class MainNode:
    """Wires amcl_pose and tf into a LapMission and publishes its commands and plans."""

    def __init__(self, config: MainConfig):
        self.config = config
        self._warn = ThrottledLog('slam_main', WARN_PERIOD)
        seed = None if config.random_seed < 0 else config.random_seed
        self.mission = LapMission(config, np.random.default_rng(seed))
        self.extrapolator = PoseExtrapolator()
        self.lock = threading.Lock()  # the pose state below: written by the amcl_pose callback, read by spin
        self.last_amcl = None
        self.amcl_trusted = False     # the last amcl_pose's covariance is within max_pose_std_xy / _yaw
        self.amcl_std = (np.inf, np.inf)
        self._last_nomotion = -np.inf
        self._nomotion_busy = threading.Event()   # a request is on its way (made off the control loop)
        self.nomotion = rospy.ServiceProxy('request_nomotion_update', Empty)
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(10.0))
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        self.drive_pub = rospy.Publisher(DRIVE_TOPIC, AckermannDriveStamped, queue_size=1)
        self.state_pub = rospy.Publisher('~state', String, queue_size=1, latch=True)
        self.result_pub = rospy.Publisher('~result', String, queue_size=1, latch=True)
        self.waypoint_pub = rospy.Publisher('waypoints', MarkerArray, queue_size=1, latch=True)
        self.path_pub = rospy.Publisher('planned_path', Path, queue_size=1, latch=True)
        self.tree_pub = rospy.Publisher('rrt_tree', MarkerArray, queue_size=1, latch=True)
        self.amcl_sub = rospy.Subscriber('amcl_pose', PoseWithCovarianceStamped, self.on_amcl, queue_size=5)
        self.last_scan = None       # (arrival [s], valid readings (N, 2) [m] in base_link, stamp)
        self.laser_mounts = {}      # scan frame -> (pose (3,) in base_frame, upside down)
        if config.obstacle_stop:
            self.scan_sub = rospy.Subscriber('scan', NumpyLaserScan, self.on_scan, queue_size=1, buff_size=2 ** 22)
        self._published_state = None
        self._result_sent = False
        self._pending_config = None   # a reconfigured MainConfig for the control loop to take at its next tick
        self.live_config = LiveConfig(config, RECONFIGURABLE, self.apply_config)

    def apply_config(self, config):
        """A reconfigured (validated) MainConfig: the control loop takes it at its next tick."""
        with self.lock:
            self._pending_config = config
            self.config = config

    def warn(self, text, key):
        """A warning, throttled to one per WARN_PERIOD [s] per key (the kind of message)."""
        self._warn(text, key)

    def odom_pose(self, stamp):
        """odom -> base_link at stamp (rospy.Time(0): latest) as (3,), or None."""
        pose, _ = lookup_pose(self.tf_buffer, self.config.odom_frame, self.config.base_frame, stamp, 0.0)
        return pose

    def on_amcl(self, msg):
        pose = pose_to_array(msg.pose.pose)
        if not np.isfinite(pose).all():
            self.warn('non-finite amcl_pose: message dropped', 'amcl_nan')
            return
        if msg.header.frame_id and msg.header.frame_id.lstrip('/') != self.config.map_frame:
            self.warn(f'amcl_pose in frame {msg.header.frame_id!r}, expected {self.config.map_frame!r}: dropped',
                      'amcl_frame')
            return
        odom = self.odom_pose(msg.header.stamp)
        if odom is None:
            odom = self.odom_pose(rospy.Time(0))
            if odom is not None:
                self.warn('no odom -> base_link at the AMCL stamp: using the latest', 'odom_latest')
        std = pose_std(msg.pose.covariance)
        trusted = pose_trusted(msg.pose.covariance, self.config.max_pose_std_xy, self.config.max_pose_std_yaw)
        with self.lock:
            self.extrapolator.on_amcl(pose, odom)
            self.amcl_std, self.amcl_trusted, self.last_amcl = std, trusted, rospy.get_time()

    def on_scan(self, msg):
        """Keep the latest usable scan with its laser mount and the odometry at its stamp (a scan without valid
        readings, of impossible angles or stamped more than scan_timeout away from now is skipped, warned)."""
        now = rospy.get_time()
        stamp = msg.header.stamp
        n = len(msg.ranges)
        problem = scan_problem(n, msg.angle_min, msg.angle_max, msg.angle_increment)
        if problem is not None:
            self.warn(f'{problem}: scan skipped', 'scan_bad')
            return
        if abs(stamp.to_sec() - now) > self.config.scan_timeout:
            self.warn(f'scan stamped {stamp.to_sec() - now:+.2f} s from now (beyond scan_timeout '
                      f'{self.config.scan_timeout} s): skipped', 'scan_stamp')
            return
        ranges = np.asarray(msg.ranges, dtype=np.float64)
        if not np.any(np.isfinite(ranges) & (ranges >= msg.range_min) & (ranges <= msg.range_max)):
            self.warn('scan without a valid range (NaN, inf or out of limits): skipped', 'scan_empty')
            return
        frame = msg.header.frame_id.strip('/') or self.config.base_frame
        mount = self.laser_mounts.get(frame)
        if mount is None:
            pose, flipped, error = lookup_mount(self.tf_buffer, self.config.base_frame, frame, 0.0)
            if pose is None:
                self.warn(f'no tf {self.config.base_frame} -> {frame}: {error}', 'scan_tf')
                return
            mount = self.laser_mounts[frame] = (pose, flipped)
        scan = LaserScan(ranges, msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max, stamp.to_sec())
        # the readings in base_link once per scan: each control tick only moves them to the pose
        scan = (now, scan_points(scan.upright() if mount[1] else scan, mount[0], (0.0, 0.0, 0.0)), stamp)
        with self.lock:
            self.last_scan = scan

    def obstacle_view(self, t):
        """(obstacles (N, 2) [m, map frame] of the latest scan or None, blind): blind when no usable scan came
        for scan_timeout s; None obstacles without obstacle_stop or without a pose to place the scan."""
        if not self.config.obstacle_stop:
            return None, False
        with self.lock:
            scan = self.last_scan
        if scan is None or t - scan[0] > self.config.scan_timeout or t < scan[0] - self.config.scan_timeout:
            return None, True
        odom = self.odom_pose(scan[2])    # the odometry at the scan's stamp (else the latest)
        if odom is None:
            odom = self.odom_pose(rospy.Time(0))
        with self.lock:
            pose = self.extrapolator.current(odom)
        if pose is None:
            return None, False
        return transform_points(pose, scan[1]), False

    def trusted_pose(self, t):
        """The pose now, or None (with a throttled warning while running) when amcl_pose is stale or its
        covariance is past max_pose_std_xy / max_pose_std_yaw."""
        running = self.mission.state == State.RUNNING
        odom_now = self.odom_pose(rospy.Time(0))
        with self.lock:
            last, trusted, std = self.last_amcl, self.amcl_trusted, self.amcl_std
            pose = self.extrapolator.current(odom_now)
        if last is None:
            return None
        if t - last > self.config.pose_timeout:
            if running:
                self.warn(f'no amcl_pose for {t - last:.1f} s: stopped', 'amcl_timeout')
            return None
        if not trusted:
            if running:
                self.warn(f'amcl_pose not trusted (std {std[0]:.2f} m, {std[1]:.2f} rad; limits '
                          f'{self.config.max_pose_std_xy} m, {self.config.max_pose_std_yaw} rad): stopped', 'untrusted')
            return None
        return pose

    def request_nomotion_update(self, t):
        """While stopped on an untrusted pose: ask amcl to update on the current scan (every
        nomotion_update_period s), so a filter that can decide from where the car stands does."""
        period = self.config.nomotion_update_period
        if period <= 0 or t - self._last_nomotion < period or self._nomotion_busy.is_set():
            return
        self._last_nomotion = t
        self._nomotion_busy.set()
        threading.Thread(target=self._call_nomotion, daemon=True).start()

    def _call_nomotion(self):
        try:
            self.nomotion()
        except (rospy.ServiceException, rospy.ROSException) as e:
            self.warn(f'request_nomotion_update failed: {e}', 'nomotion')
        finally:
            self._nomotion_busy.clear()

    def publish_state(self):
        name = self.mission.state.name
        if name != self._published_state:
            self.state_pub.publish(String(name))
            self._published_state = name
            rospy.loginfo(f'slam_main: state {name}')

    def send(self, drive):
        msg = AckermannDriveStamped()
        msg.header.stamp = rospy.Time.now()
        msg.header.frame_id = self.config.base_frame
        msg.drive.speed = float(drive.speed)
        msg.drive.steering_angle = float(drive.steering)
        msg.drive.acceleration = float(drive.acceleration)
        self.drive_pub.publish(msg)

    def init_and_plan(self):
        """INIT + PATH_PLANNING; False when the node must stop (error logged and published)."""
        cfg = self.config
        self.publish_state()
        try:
            if not cfg.map_file:
                raise MapError('parameter ~map_file is empty: set it to the map_server YAML')
            rot = RotatedMap.from_occupancy(load_map(cfg.map_file))
        except MapError as e:
            self.mission.error = str(e)
            self.mission.state = State.FINISH
            return False
        self.mission.state = State.PATH_PLANNING
        self.publish_state()
        if not self.mission.plan(rot):
            return False
        c = self.mission.circuit
        stamp = rospy.Time.now()
        self.waypoint_pub.publish(waypoint_markers(c.waypoints.points, cfg.map_frame, stamp))
        self.path_pub.publish(path_msg(np.vstack([c.path, c.path[:1]]), cfg.map_frame, stamp))
        if cfg.publish_tree and c.tree is not None and len(c.tree.states) > 1:
            self.tree_pub.publish(tree_markers(c.tree.edges_world(), cfg.map_frame, stamp))
        limit = f'{c.kappa_limit:.3f}' + (" (the car's own limit: no loop within max_alpha)" if c.fallback else '')
        rospy.loginfo(f'slam_main: {len(c.waypoints.points)} waypoints, path {self.mission.pursuit.length:.1f} m '
                      f'(smoothed: {c.smoothed}, max curvature {np.abs(c.kappa).max():.3f} 1/m of {limit}, '
                      f'min clearance {c.clearance.min():.2f} m), planned in {c.planning_time:.2f} s (median RRT '
                      f'segment {1000 * np.median(c.segment_times) if len(c.segment_times) else 0.0:.1f} ms)')
        return True

    def finish(self):
        self.publish_state()
        if not self._result_sent:
            result = self.mission.result()
            self.result_pub.publish(String(json.dumps(result)))
            self._result_sent = True
            if self.mission.error:
                rospy.logerr(f'slam_main: not driving: {self.mission.error}')
            else:
                rospy.loginfo(f'slam_main: finished: {json.dumps(result)}')

    def spin(self):
        rate = rospy.Rate(self.config.rate)
        ok = self.init_and_plan()
        if not ok:
            self.finish()
        while not rospy.is_shutdown():
            with self.lock:
                pending, self._pending_config = self._pending_config, None
            if pending is not None:
                self.mission.set_config(pending)
            t = rospy.get_time()
            pose = self.trusted_pose(t)
            if pose is None and self.mission.state == State.RUNNING and self.last_amcl is not None:
                self.request_nomotion_update(t)
            obstacles, blind = self.obstacle_view(t)
            if blind and self.mission.state == State.RUNNING and pose is not None:
                self.warn(f'no usable scan for {self.config.scan_timeout} s: stopped', 'scan_timeout')
            elif self.mission.obstacle is not None:
                self.warn(f'obstacle {self.mission.obstacle:.2f} m ahead on the path: stopped', 'obstacle')
            try:
                drive = self.mission.tick(t, pose, obstacles, blind)
            except (ValueError, FloatingPointError) as e:  # a bad pose: stop this tick, keep running
                self.warn(f'control step failed ({e}): stop', 'control')
                drive = None
            if drive is None:
                drive = self.mission.stop(t)
            self.send(drive)
            self.publish_state()
            if self.mission.state == State.FINISH:
                self.finish()
            try:
                rate.sleep()
            except rospy.ROSTimeMovedBackwardsException:
                self.warn('time moved backwards', 'time_backwards')
            except rospy.ROSInterruptException:
                break


def main():
    rospy.init_node('slam_main')
    config = load_config_or_exit(MainConfig)
    MainNode(config).spin()
