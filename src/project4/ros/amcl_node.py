"""amcl: adaptive Monte Carlo localization (project4.localization.AmclFilter) with ROS amcl's interface.

Subscribes
  scan (sensor_msgs/LaserScan); initialpose (geometry_msgs/PoseWithCovarianceStamped);
  map (nav_msgs/OccupancyGrid) when ~use_map_topic (else the map comes from the `static_map` service).
Publishes
  amcl_pose (geometry_msgs/PoseWithCovarianceStamped, frame ~global_frame_id, latched): the heaviest
    cluster's weighted mean, and as ROS amcl the whole set's covariance (less the random poses just
    injected): it spans every hypothesis, so an ambiguous filter never reports a confident pose;
  ~hypotheses (geometry_msgs/PoseArray, latched) and ~hypothesis_weights (std_msgs/Float32MultiArray):
    the clusters' means, heaviest first, and their shares of the weight, with every amcl_pose;
  particlecloud (geometry_msgs/PoseArray, at most ~gui_publish_rate Hz, latched);
  tf ~global_frame_id -> ~odom_frame_id, stamped scan time + ~transform_tolerance (~tf_broadcast).
Services
  global_localization (std_srvs/Empty), request_nomotion_update (std_srvs/Empty), set_map (nav_msgs/SetMap).
Needs tf ~odom_frame_id -> ~base_frame_id at each scan's stamp (waits up to 0.3 s) and ~base_frame_id ->
the scan's frame. Parameters: project4.localization.AmclConfig (ROS amcl's names and defaults); an
unknown model type or an impossible value stops the node at start with one clear line.

Saved pose: as ROS amcl, every 1 / ~save_pose_rate s the estimate goes to ~initial_pose_x/y/a and
~initial_cov_xx/yy/aa, so that amcl started again (a launch file's respawn="true") begins where it was. With it
goes ~saved_pose (ours): that pose, the odom -> base_link pose at its stamp and the stamp. A restarted amcl
whose ~initial_pose_* still hold the saved pose moves it on by the odometry since the stamp at its first scan
(the car drove on while amcl was down); after an initial pose set by anyone else, or on another timeline
(the scan older than the stamp), it starts from ~initial_pose_* as they are.

Live reconfiguration: a dynamic_reconfigure server (~set_parameters, ~parameter_descriptions,
~parameter_updates) offers the parameters of ROS amcl's AMCL.cfg (localization.config.RECONFIGURABLE); a change
applies from the next update on, the particles kept (AmclFilter.set_config).

Bad input never kills the node: NaN-only or empty scans, a changing number of ranges, non-finite angles, a
missing tf, a stray scan (stamped more than 1 s in the future, or before the previous one while the clock did
not go back: project4.ros.scan_stamps) and time going backwards (a bag looping: the tf buffer is cleared and
the odometry reference reset) each give a throttled warning, and the scan is skipped or used as far as it is valid. "Backwards" is
judged against the latest scan whose odom tf was found, so one scan stamped in the future without tf does
not reset the filter.

Diagnostics (ours): with the environment variable P4_AMCL_TRACE=FILE the node appends one CSV line per
filter update to FILE (TRACE_FIELDS: wall clock, scan stamp and ROS time [s], update duration [ms],
particles, lost / global-lost flags, injection probability, travel while lost [m], estimate and clusters).
"""
import os
import threading
import time
import warnings

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap, SetMap, SetMapResponse
from std_msgs.msg import Float32MultiArray
from std_srvs.srv import Empty, EmptyResponse
from tf2_msgs.msg import TFMessage

from project4.geometry import compose, relative
from project4.localization import AmclConfig, AmclFilter, Mode, scan_problem
from project4.localization.config import RECONFIGURABLE
from project4.ros.conversions import covariance_6x6_to_3x3, msg_to_occupancy_map, pose_to_array, scan_from_msg
from project4.ros.fast_messages import (NumpyLaserScan, ParticleCloud, PlanarPoseWithCovariance, PlanarTransforms,
                                        WeightArray)
from project4.ros.interface import NodeInterface, Param, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.reconfigure import LiveConfig
from project4.ros.scan_stamps import scan_stamp_problem
from project4.ros.sim_clock import use_lean_clock
from project4.ros.tf_lookup import TfListener, lookup_mount

WARN_PERIOD = 5.0       # [s] between repeats of one warning
TF_TIMEOUT = 0.3        # [s] (ROS time) wait for the odom tf at a scan's stamp: the scan matcher's tf for
#                         a scan comes after its match, 0.1 s and more behind on a loaded machine (amcl's
#                         tf MessageFilter waits too); waiting less dropped ~5 % of the scans
TF_CACHE = 30.0         # [s] of tf kept
BACKWARDS_SLACK = 0.5   # [s] a scan this much older than the previous one means time went backwards
SCAN_CHECK_PERIOD = 15.0  # [s] of ROS time without a scan before the warning (as ROS amcl)
HOUSEKEEPING_WAKE = 1.0   # [s wall] between the housekeeping thread's checks
SAVED_POSE_KEYS = ('x', 'y', 'a', 'odom_x', 'odom_y', 'odom_a', 'stamp')   # ~saved_pose's entries
SAVED_POSE_MATCH = 1e-6   # [m, rad] ~initial_pose_* equal to ~saved_pose's pose: nobody set another since
SCAN_READ_SIZE = 2 ** 22  # [bytes] per socket read of the scan topic: every waiting scan in one read, so that
#                           the queue keeps the newest (a shorter read takes the oldest waiting ones first, and a
#                           slow update while lost falls further behind)
SCAN_QUEUE = 5            # scans kept when the node falls behind (125 ms at 40 Hz; older ones are dropped: while
#                           lost, an update can take longer than a scan period, and a longer queue only adds lag)
TRACE_FIELDS = ('wall', 'stamp', 'ros_now', 'update_ms', 'particles', 'lost', 'global_lost', 'random_fraction',
                'lost_travel', 'resampled', 'x', 'y', 'a', 'cluster_weight', 'clusters')


INTERFACE = NodeInterface(
    executable='amcl',
    summary="KLD-sampling Monte Carlo localization (project4.localization.AmclFilter) with ROS amcl's parameters, "
            "topics and services.",
    usage='rosrun project4 amcl',
    config=AmclConfig,
    params=(Param('saved_pose', 'dict', None, 'written by the node every 1 / ~save_pose_rate s with '
                  '~initial_pose_*: x, y, a (the pose saved there), odom_x, odom_y, odom_a (odom -> base_link at '
                  'its stamp), stamp [s]; read at start to move the saved pose on by the odometry since'),),
    subscribes=(
        Topic('scan', 'sensor_msgs/LaserScan', 'the laser scans (a laser mounted upside down works)'),
        Topic('initialpose', 'geometry_msgs/PoseWithCovarianceStamped',
              'restart the filter around this pose (frame ~global_frame_id)'),
        Topic('map', 'nav_msgs/OccupancyGrid', 'the map', when='~use_map_topic'),
    ),
    publishes=(
        Topic('amcl_pose', 'geometry_msgs/PoseWithCovarianceStamped',
              "latched: the heaviest cluster's weighted mean and the set's covariance (it spans every "
              'hypothesis), frame ~global_frame_id'),
        Topic('particlecloud', 'geometry_msgs/PoseArray', 'latched: the particles, at most ~gui_publish_rate Hz'),
        Topic('~hypotheses', 'geometry_msgs/PoseArray', "latched: the clusters' means, heaviest first, with every "
              'amcl_pose'),
        Topic('~hypothesis_weights', 'std_msgs/Float32MultiArray', "latched: the clusters' shares of the weight, "
              'in the order of ~hypotheses'),
    ),
    services=(
        Topic('global_localization', 'std_srvs/Empty', 'spread the particles over the free space'),
        Topic('request_nomotion_update', 'std_srvs/Empty', 'a filter update with the next scan, without motion'),
        Topic('set_map', 'nav_msgs/SetMap', 'a new map and the initial pose on it'),
    ),
    service_calls=(Topic('static_map', 'nav_msgs/GetMap', 'the map, at start', when='~use_map_topic false'),),
    tf_broadcasts=(Transform('~global_frame_id', '~odom_frame_id', 'the correction of the odometry, dated '
                             'scan time + ~transform_tolerance', when='~tf_broadcast'),),
    tf_needs=(Transform('~odom_frame_id', '~base_frame_id', "the odometry at each scan's stamp (waits up to 0.3 s)"),
              Transform('~base_frame_id', 'the scan frame', 'where the laser is mounted')),
    notes='dynamic_reconfigure (service `~set_parameters`, topics `~parameter_descriptions`, `~parameter_updates`; '
          '`rosrun dynamic_reconfigure dynparam set /amcl max_particles 1000`): ' + ', '.join(
              f'`{name}` [{lo}, {hi}]' for name, (lo, hi) in RECONFIGURABLE.items()) + ' (the ranges of ROS amcl\'s '
          'AMCL.cfg). A change applies from the next update on; the particles are kept, the next resampling takes '
          'the new particle limits.',
)


class AmclNode:
    """Wires scans, tf, the map and the services to one AmclFilter."""

    def __init__(self, config):
        self.config = config
        self.lock = threading.RLock()
        self.filter = None
        self.pending_initial_pose = None
        self.pending_global = False          # a global_localization call that came before the map
        self.laser_mounts = {}             # scan frame -> (pose (3,) in base_frame_id, upside down)
        self.last_stamp = None
        self.last_count = None
        self.latest_map_to_odom = None
        self.estimate_odom = None           # (odom -> base_link (3,), stamp [s]) of the latest estimate
        self.resume = self.saved_pose_from_server()   # (saved pose (3,), cov, odom (3,), stamp) or None
        self.last_cloud_time = None
        self.last_scan_wall = None
        self.map_received = False
        self.tf_tolerance = rospy.Duration(config.transform_tolerance)
        self.trace = None
        trace = os.environ.get('P4_AMCL_TRACE')
        if trace:
            try:
                self.trace = open(trace, 'a', encoding='utf-8', buffering=1)
                self.trace.write(','.join(TRACE_FIELDS) + '\n')
            except OSError as e:
                rospy.logwarn(f'amcl: cannot write P4_AMCL_TRACE {trace!r}: {e}')
                self.trace = None
        self.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(TF_CACHE))
        # the odometry (odom -> base_link) as a history of planar poses, read without a Python object per field;
        # its own map -> odom broadcasts dropped unread (never looked up)
        self.tf_listener = TfListener(self.tf_buffer, ignore_own=True,
                                      track=(config.odom_frame_id, config.base_frame_id), cache_time=TF_CACHE)
        # synchronous publishing (queue_size None): publish() writes to each subscriber's socket itself, where
        # a queued publisher hands the bytes to a writer thread per connection (a thread wake-up per message
        # and subscriber); a subscriber that stops reading would then delay the scans, not lose poses
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            self.pose_pub = rospy.Publisher('amcl_pose', PoseWithCovarianceStamped, queue_size=None, latch=True)
            self.cloud_pub = rospy.Publisher('particlecloud', ParticleCloud, queue_size=None, latch=True)
            self.tf_pub = rospy.Publisher('/tf', TFMessage, queue_size=None)   # tf2_ros.TransformBroadcaster's
            # the filter's hypotheses (its clusters' means, heaviest first) and their weights, with every pose
            self.hypotheses_pub = rospy.Publisher('~hypotheses', PoseArray, queue_size=None, latch=True)
            self.hypothesis_weights_pub = rospy.Publisher('~hypothesis_weights', Float32MultiArray, queue_size=None,
                                                          latch=True)
        rospy.Service('global_localization', Empty, self.on_global_localization)
        rospy.Service('request_nomotion_update', Empty, self.on_nomotion_update)
        rospy.Service('set_map', SetMap, self.on_set_map)
        rospy.Subscriber('initialpose', PoseWithCovarianceStamped, self.on_initial_pose, queue_size=2)
        if config.use_map_topic:
            rospy.Subscriber('map', OccupancyGrid, self.on_map, queue_size=1)
            rospy.loginfo('amcl: subscribed to the map topic')
        else:
            self.request_map()
        # ranges as a float32 array (np.frombuffer), not a tuple of Python floats
        # a queue of scans (ROS amcl's filter holds 100) so that a busy moment delays scans instead of
        # dropping them
        rospy.Subscriber('scan', NumpyLaserScan, self.on_scan, queue_size=SCAN_QUEUE, buff_size=SCAN_READ_SIZE)
        # saving the pose to the parameter server (ROS amcl does it from its laser callback, every
        # 1 / save_pose_rate s of ROS time) and the no-scan check run on a thread of their own that waits in
        # wall time: a rospy.Timer's thread wakes with every /clock message under simulated time
        self.last_save_time = None
        self.last_scan_check = None
        self.save_requested = threading.Event()
        threading.Thread(target=self.housekeeping, name='amcl_housekeeping', daemon=True).start()
        self.live_config = LiveConfig(config, RECONFIGURABLE, self.apply_config)

    def apply_config(self, config):
        """A reconfigured AmclConfig, in effect from the next update (ValueError: refused, nothing changed)."""
        with self.lock:
            if self.filter is not None:
                self.filter.set_config(config)
            self.config = config

    # -- map --------------------------------------------------------------------------------------
    def request_map(self):
        """Call static_map until it answers (amcl blocks at start the same way)."""
        rospy.loginfo('amcl: requesting the map from static_map')
        get_map = rospy.ServiceProxy('static_map', GetMap)
        while not rospy.is_shutdown():
            try:
                get_map.wait_for_service(timeout=2.0)
                self.handle_map(get_map().map)
                return
            except (rospy.ROSException, rospy.ServiceException) as e:
                rospy.logwarn_throttle(WARN_PERIOD, f'amcl: request for map failed ({e}); trying again...')
                rospy.sleep(0.5)

    def on_map(self, msg):
        if self.config.first_map_only and self.map_received:
            return
        self.handle_map(msg)

    def handle_map(self, msg, mean=None, cov=None):
        """Build or re-seed the filter on a new map message; returns False if the map is unusable."""
        try:
            occ = msg_to_occupancy_map(msg)
        except ValueError as e:
            rospy.logwarn(f'amcl: ignoring unusable map: {e}')
            return False
        if msg.header.frame_id and msg.header.frame_id.strip('/') != self.config.global_frame_id:
            rospy.logwarn(f'amcl: map frame {msg.header.frame_id!r} is not global_frame_id '
                          f'{self.config.global_frame_id!r}')
        rospy.loginfo(f'amcl: received a {occ.width} x {occ.height} map @ {occ.resolution:.3f} m/cell')
        if mean is None:
            mean, cov = self.pose_from_server()
        else:
            self.resume = None                # set_map's initial pose wins over the saved one
        with self.lock:
            try:
                if self.filter is None:
                    filt = AmclFilter(occ, self.config)
                    filt.initialize(mean, cov)
                    self.filter = filt
                else:
                    self.filter.set_map(occ, mean, cov)
            except ValueError as e:
                rospy.logerr(f'amcl: cannot localize on this map: {e}')
                return False
            self.latest_map_to_odom = None
            self.map_received = True
            if self.pending_initial_pose is not None:
                self.filter.initialize(*self.pending_initial_pose)
                self.pending_initial_pose = None
            if self.pending_global:
                rospy.loginfo('amcl: initializing with uniform distribution over free space')
                self.filter.global_localization()
                self.pending_global = False
        return True

    def saved_pose_from_server(self):
        """(pose (3,), cov (3, 3), odom pose (3,), stamp [s]) of ~saved_pose when ~initial_pose_* still hold its
        pose (this node saved them before it restarted), else None."""
        saved = rospy.get_param('~saved_pose', None)
        if not isinstance(saved, dict):
            return None
        try:
            values = np.array([float(saved[k]) for k in SAVED_POSE_KEYS])
        except (KeyError, TypeError, ValueError):
            rospy.logwarn(f'amcl: ignoring ~saved_pose without {", ".join(SAVED_POSE_KEYS)}: {saved!r}')
            return None
        mean, cov = self.pose_from_server()
        if not np.all(np.isfinite(values)) or np.abs(values[:3] - mean).max() > SAVED_POSE_MATCH:
            return None
        return mean, cov, values[3:6], values[6]

    def resume_saved_pose(self, odom, stamp):
        """At the first scan after a restart: the filter re-initialized at the saved pose moved on by the odometry
        from the saved odom pose to `odom` (3,) (at scan time `stamp` [s]), unless that scan is older than the
        save (another timeline)."""
        mean, cov, odom_then, t_then = self.resume
        self.resume = None
        if stamp < t_then:
            rospy.loginfo(f'amcl: the saved pose is from a later time ({t_then:.3f} s > {stamp:.3f} s): '
                          'starting from ~initial_pose_* as they are')
            return
        pose = compose(mean, relative(odom_then, odom))
        moved = float(np.hypot(*(pose[:2] - mean[:2])))
        rospy.loginfo(f'amcl: resuming from the saved pose {mean[0]:.3f} {mean[1]:.3f} {mean[2]:.3f} moved on by '
                      f'{moved:.2f} m of odometry since its stamp: {pose[0]:.3f} {pose[1]:.3f} {pose[2]:.3f}')
        self.filter.initialize(pose, cov)

    def pose_from_server(self):
        """(mean (3,), cov (3, 3)) from ~initial_pose_* / ~initial_cov_* (NaN values keep the config's)."""
        c = self.config
        vals = []
        for name, default in (('initial_pose_x', c.initial_pose_x), ('initial_pose_y', c.initial_pose_y),
                              ('initial_pose_a', c.initial_pose_a), ('initial_cov_xx', c.initial_cov_xx),
                              ('initial_cov_yy', c.initial_cov_yy), ('initial_cov_aa', c.initial_cov_aa)):
            try:
                v = float(rospy.get_param('~' + name, default))
            except (TypeError, ValueError):
                v = default
            vals.append(default if not np.isfinite(v) else v)
        return np.array(vals[:3]), np.diag(vals[3:])

    # -- callbacks ----------------------------------------------------------------------------------
    def pose_from(self, msg):
        """(mean (3,), cov (3, 3)) of a PoseWithCovarianceStamped in the global frame, moved on to now by the
        odometry since its stamp; None (with a warning) for another frame or NaN values."""
        frame = msg.header.frame_id.strip('/')
        if frame and frame != self.config.global_frame_id:
            rospy.logwarn(f'amcl: ignoring initial pose in frame {frame!r}; it must be in '
                          f'{self.config.global_frame_id!r}')
            return None
        mean = pose_to_array(msg.pose.pose)
        cov = covariance_6x6_to_3x3(msg.pose.covariance)
        if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
            rospy.logwarn('amcl: ignoring an initial pose with NaN values')
            return None
        return self.moved_since(mean, msg.header.stamp), cov

    def on_initial_pose(self, msg):
        pose = self.pose_from(msg)
        if pose is None:
            return
        mean, cov = pose
        rospy.loginfo(f'amcl: setting pose: {mean[0]:.3f} {mean[1]:.3f} {mean[2]:.3f}')
        with self.lock:
            self.resume = None
            if self.filter is None:
                self.pending_initial_pose = (mean, cov)
                self.pending_global = False           # the later request wins
                return
            try:
                self.filter.initialize(mean, cov)
            except ValueError as e:
                rospy.logwarn(f'amcl: ignoring initial pose: {e}')

    def moved_since(self, pose, stamp):
        """pose (3,) of base_link at `stamp` (map frame) moved on by the odometry since then (as amcl does for
        an initial pose from the past); unchanged for a zero stamp or without the tf."""
        if stamp.is_zero():
            return pose
        c = self.config
        now, error = self.tf_listener.pose(c.odom_frame_id, c.base_frame_id, rospy.Time(0))
        if now is not None:
            latest = self.tf_listener.latest_stamp(c.odom_frame_id, c.base_frame_id)
            if latest is None or stamp >= latest:
                return pose          # no odometry after the stamp yet
            then, error = self.tf_listener.pose(c.odom_frame_id, c.base_frame_id, stamp)
            if then is not None:
                return compose(pose, relative(then, now))
        rospy.logwarn(f'amcl: initial pose taken as it is: no odometry since its stamp ({error})')
        return pose

    def on_global_localization(self, _req):
        with self.lock:
            self.resume = None
            if self.filter is None:
                rospy.loginfo('amcl: global_localization before the map: done once the map arrives')
                self.pending_global = True
                self.pending_initial_pose = None      # the later request wins
            else:
                rospy.loginfo('amcl: initializing with uniform distribution over free space')
                self.filter.global_localization()
        return EmptyResponse()

    def on_nomotion_update(self, _req):
        # a flag the next update reads: no need to wait for the scan being processed (the lock)
        f = self.filter
        if f is not None:
            f.request_nomotion_update()
        return EmptyResponse()

    def on_set_map(self, req):
        pose = self.pose_from(req.initial_pose)
        ok = pose is not None and self.handle_map(req.map, *pose)
        return SetMapResponse(success=bool(ok))

    def on_scan(self, msg):
        self.last_scan_wall = rospy.get_time()   # ROS time of the latest scan's arrival
        with self.lock:
            if self.filter is None:
                rospy.logwarn_throttle(WARN_PERIOD, 'amcl: no map yet; ignoring scans')
                return
            self.process_scan(msg)

    def process_scan(self, msg):
        c = self.config
        stamp = msg.header.stamp
        t = stamp.to_sec()
        problem = scan_stamp_problem(t, rospy.get_time(), self.last_stamp)
        if problem is not None:
            rospy.logwarn_throttle(WARN_PERIOD, f'amcl: {problem}; scan ignored')
            return
        if self.last_stamp is not None and t < self.last_stamp - BACKWARDS_SLACK:
            rospy.logwarn(f'amcl: time went backwards ({self.last_stamp:.3f} -> {t:.3f} s); '
                          'clearing the tf buffer and the odometry reference')
            self.tf_listener.clear()
            self.filter.reset_odometry()
            self.latest_map_to_odom = None
            self.last_cloud_time = None
            self.last_stamp = t     # the new timeline starts here, whether or not this scan can be used
        n = len(msg.ranges)
        problem = scan_problem(n, msg.angle_min, msg.angle_max, msg.angle_increment)
        if problem is not None:
            rospy.logwarn_throttle(WARN_PERIOD, f'amcl: {problem}; scan ignored')
            return
        if self.last_count is not None and n != self.last_count:
            rospy.logwarn_throttle(WARN_PERIOD, f'amcl: scan size changed from {self.last_count} to {n} ranges')
        self.last_count = n
        frame = msg.header.frame_id.strip('/') or c.base_frame_id
        mount = self.laser_mounts.get(frame)
        if mount is None:
            pose, flipped, error = lookup_mount(self.tf_buffer, c.base_frame_id, frame, TF_TIMEOUT)
            if pose is None:
                rospy.logwarn_throttle(WARN_PERIOD, f'amcl: no tf {c.base_frame_id} -> {frame}: {error}')
                return
            if flipped:
                rospy.loginfo(f'amcl: laser {frame!r} is mounted upside down: its beams are taken in reverse')
            mount = self.laser_mounts[frame] = (pose, flipped)
        laser, flipped = mount
        odom, error = self.tf_listener.wait_pose(c.odom_frame_id, c.base_frame_id, stamp, TF_TIMEOUT)
        if odom is None:
            rospy.logwarn_throttle(WARN_PERIOD, f'amcl: no tf {c.odom_frame_id} -> {c.base_frame_id}: {error}')
            return
        # Only a scan that tf can place in time moves the clock on: a single scan stamped in the future
        # (no tf for it) must not make the next good scans look like time going backwards, whose reset
        # (tf buffer cleared, odometry reference taken again a scan or two later) loses the motion
        # driven meanwhile (0.4 m at 0.8 m/s in amcl.test's bad-input phase).
        self.last_stamp = t
        if self.resume is not None:
            self.resume_saved_pose(odom, t)
        t0 = time.perf_counter()
        try:
            scan = scan_from_msg(msg)
            result = self.filter.update(odom, scan.upright() if flipped else scan, laser)
        except ValueError as e:
            rospy.logwarn_throttle(WARN_PERIOD, f'amcl: scan ignored: {e}')
            return
        update_ms = 1000.0 * (time.perf_counter() - t0)
        if result.updated and result.n_beams == 0:
            rospy.logwarn_throttle(WARN_PERIOD, 'amcl: scan has no valid range (NaN, inf or out of limits)')
        if result.updated:
            self.publish_cloud(stamp)
        if result.estimate is not None:
            self.publish_pose(result.estimate, stamp)
            self.latest_map_to_odom = self.filter.map_to_odom(odom)
            self.estimate_odom = (odom, t)
        if c.tf_broadcast and self.latest_map_to_odom is not None:
            tf_stamp = stamp + self.tf_tolerance
            self.tf_pub.publish(PlanarTransforms([(self.latest_map_to_odom, c.global_frame_id, c.odom_frame_id,
                                                   tf_stamp)]))
        if self.trace is not None and result.updated:   # after publishing: diagnostics never delay the pose
            self.write_trace(t, update_ms, result)
        if c.save_pose_rate > 0 and self.latest_map_to_odom is not None and (
                self.last_save_time is None or t - self.last_save_time >= 1.0 / c.save_pose_rate):
            self.last_save_time = t
            self.save_requested.set()

    # -- output -------------------------------------------------------------------------------------
    def write_trace(self, stamp, update_ms, result):
        f = self.filter
        est = f.estimate
        row = (time.time(), stamp, rospy.get_time(), update_ms, result.n_particles, int(f.lost),
               int(f.mode is Mode.GLOBAL), f.recovery.random_fraction, f.lost_travel, int(result.resampled),
               est.pose[0], est.pose[1], est.pose[2], est.weight, est.n_clusters)
        try:
            self.trace.write(','.join(f'{v:.6f}' if isinstance(v, float) else str(v) for v in row) + '\n')
        except (OSError, ValueError) as e:   # a full disk or a closed file must not stop localization
            rospy.logwarn(f'amcl: P4_AMCL_TRACE disabled: {e}')
            self.trace = None

    def publish_pose(self, estimate, stamp):
        frame = self.config.global_frame_id
        self.pose_pub.publish(PlanarPoseWithCovariance(estimate.pose, estimate.cov, frame, stamp))
        clusters = self.filter.clusters
        self.hypotheses_pub.publish(ParticleCloud([c.mean for c in clusters], frame, stamp))
        self.hypothesis_weights_pub.publish(WeightArray([c.weight for c in clusters]))

    def publish_cloud(self, stamp):
        rate = self.config.gui_publish_rate
        now = rospy.get_time()
        if rate > 0 and self.last_cloud_time is not None and now - self.last_cloud_time < 1.0 / rate:
            return
        if self.cloud_pub.get_num_connections() == 0 and self.last_cloud_time is not None:
            return
        self.last_cloud_time = now
        self.cloud_pub.publish(ParticleCloud(self.filter.particles, self.config.global_frame_id, stamp))

    def housekeeping(self):
        """Save the pose when the scan callback asks for it; warn when no scan came for SCAN_CHECK_PERIOD."""
        while not rospy.is_shutdown():
            if self.save_requested.wait(HOUSEKEEPING_WAKE):
                self.save_requested.clear()
                try:
                    self.save_pose()
                except (rospy.ROSException, OSError) as e:   # the master gone (shutting down)
                    rospy.logwarn_throttle(WARN_PERIOD, f'amcl: cannot save the pose: {e}')
            now = rospy.get_time()
            if self.last_scan_check is None or now < self.last_scan_check:
                self.last_scan_check = now
            elif now - self.last_scan_check >= SCAN_CHECK_PERIOD:
                self.last_scan_check = now
                self.check_scans()

    def save_pose(self):
        """The latest estimate into ~initial_pose_* / ~initial_cov_* (as ROS amcl), then ~saved_pose."""
        with self.lock:
            if self.filter is None or self.latest_map_to_odom is None or self.estimate_odom is None:
                return
            est = self.filter.estimate
            odom, stamp = self.estimate_odom
        for name, v in (('initial_pose_x', est.pose[0]), ('initial_pose_y', est.pose[1]),
                        ('initial_pose_a', est.pose[2]), ('initial_cov_xx', est.cov[0, 0]),
                        ('initial_cov_yy', est.cov[1, 1]), ('initial_cov_aa', est.cov[2, 2])):
            rospy.set_param('~' + name, float(v))
        values = (*est.pose, *odom, stamp)
        rospy.set_param('~saved_pose', {k: float(v) for k, v in zip(SAVED_POSE_KEYS, values)})

    def check_scans(self):
        if self.last_scan_wall is None or rospy.get_time() - self.last_scan_wall > SCAN_CHECK_PERIOD:
            rospy.logwarn(f'amcl: no laser scan received for 15 s; check that data is published on '
                          f'{rospy.resolve_name("scan")}')


def main():
    use_lean_clock()
    rospy.init_node('amcl')
    config = load_config_or_exit(AmclConfig, known=INTERFACE.extra_parameter_names())
    AmclNode(config)
    rospy.spin()
