"""laser_scan_matcher: PL-ICP laser odometry (project4.scan_matching), with laser_scan_matcher's interface.

Subscribes
  scan (sensor_msgs/LaserScan);
  imu/data (sensor_msgs/Imu, angular_velocity.z) when ~use_imu (the simulator publishes /imu: remap);
  ~odom_topic, default `wheel_odom` (nav_msgs/Odometry, wheel odometry) when ~use_odom. It is not `odom`
  because this node publishes its own odometry there.
Publishes
  tf ~fixed_frame -> ~base_frame (~publish_tf); pose2D (geometry_msgs/Pose2D, ~publish_pose);
  pose_stamped, pose_with_covariance, pose_with_covariance_stamped (~publish_pose_stamped, ...);
  odom (nav_msgs/Odometry: frame ~fixed_frame, child ~base_frame, body twist, covariances; ~publish_odom);
  ~diagnostics (std_msgs/String, every second of wall time: the counters of scans, matches, fallbacks, degenerate matches,
  keyframes, resets, scans predicted with the IMU / wheel odometry; a fallback is also logged, throttled).
Needs tf ~base_frame -> the scan's frame (static; looked up once, scans wait for it with a throttled warning;
the node listens to tf only until it has the mount of every scan frame seen).
Parameters: project4.scan_matching.config.LaserScanMatcherConfig (laser_scan_matcher's names).
A stray scan (stamped more than 1 s in the future, or before the previous one while the clock did not go back)
is skipped with a throttled warning (project4.ros.scan_stamps): one stray scan must not reset the odometry.
"""
import threading
import time
import warnings

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Pose2D, PoseStamped, PoseWithCovariance, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from project4.ros.conversions import array_to_pose, covariance_3x3_to_6x6, pose_to_array, scan_from_msg
from project4.ros.fast_messages import NumpyLaserScan, PlanarOdometry, PlanarTransforms
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.scan_stamps import scan_stamp_problem
from project4.ros.sim_clock import use_lean_clock
from project4.ros.tf_lookup import TfListener, lookup_mount
from project4.scan_matching.config import ACCEPTED_WITHOUT_EFFECT, LaserScanMatcherConfig
from project4.scan_matching.keyframe_odometry import FALLBACK, REINITIALISED, RESET, SKIPPED, KeyframeOdometry
from project4.scan_matching.prediction_inputs import PoseBuffer, YawRateBuffer

WARN_PERIOD = 5.0  # [s] between repeats of one warning
NOT_ESTIMATED = 1e6  # variance published for z, roll, pitch (and the cap of the twist variances)
DIAGNOSTICS_PERIOD = 1.0  # [s wall] between ~diagnostics messages


INTERFACE = NodeInterface(
    executable='laser_scan_matcher',
    summary="PL-ICP laser odometry against keyframes (project4.scan_matching) with laser_scan_matcher's "
            "parameters and topics.",
    usage='rosrun project4 laser_scan_matcher',
    config=LaserScanMatcherConfig,
    subscribes=(
        Topic('scan', 'sensor_msgs/LaserScan', 'the laser scans'),
        Topic('imu/data', 'sensor_msgs/Imu', 'yaw rate (angular_velocity.z) for the rotation prediction',
              when='~use_imu'),
        Topic('wheel_odom', 'nav_msgs/Odometry', 'wheel odometry for the prediction', when='~use_odom',
              param='odom_topic'),
    ),
    publishes=(
        Topic('pose2D', 'geometry_msgs/Pose2D', 'the pose in ~fixed_frame', when='~publish_pose'),
        Topic('pose_stamped', 'geometry_msgs/PoseStamped', 'the pose', when='~publish_pose_stamped'),
        Topic('pose_with_covariance', 'geometry_msgs/PoseWithCovariance', 'the pose and its covariance',
              when='~publish_pose_with_covariance'),
        Topic('pose_with_covariance_stamped', 'geometry_msgs/PoseWithCovarianceStamped',
              'the pose and its covariance', when='~publish_pose_with_covariance_stamped'),
        Topic('odom', 'nav_msgs/Odometry', 'pose, body twist and covariances, frame ~fixed_frame',
              when='~publish_odom'),
        Topic('~diagnostics', 'std_msgs/String', 'latched, 1 Hz: counts of scans, matches, fallbacks, keyframes'),
    ),
    tf_broadcasts=(Transform('~fixed_frame', '~base_frame', 'the matched pose', when='~publish_tf'),),
    tf_needs=(Transform('~base_frame', 'the scan frame', 'where the laser is mounted (looked up once)'),),
)


def pose_covariance_36(cov3, cfg):
    """(x, y, yaw) covariance (3, 3) + the configured floors -> 36 row-major values (z, roll, pitch 1e6)."""
    floors = np.diag([cfg.position_covariance[0], cfg.position_covariance[1], cfg.orientation_covariance[2]])
    return covariance_3x3_to_6x6(np.asarray(cov3, dtype=float) + floors, unobserved=NOT_ESTIMATED)


class ScanMatcherNode:
    """Wires LaserScan/Imu/Odometry messages to a KeyframeOdometry and publishes its output."""

    def __init__(self, config):
        self.config = config
        self._warned = {}                        # warning key -> wall time it was last logged
        self.odometry = None                     # built at the first scan, when the laser offset is known
        self.odometry_mount = None               # the laser offset it was built with
        self.laser_offsets = {}                  # scan frame -> ((3,) laser pose in base_frame, upside down)
        self.last_scan_stamp = None
        self.predictions = {'imu': 0, 'odom': 0}  # scans whose prediction used the IMU / wheel odometry
        self.imu = YawRateBuffer()
        self.wheel = PoseBuffer()
        self.lock = threading.Lock()             # the buffers are filled and read from different callbacks
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = TfListener(self.tf_buffer)   # until the laser mounts are known (laser_offset)
        # synchronous publishing (queue_size None): publish() writes to each subscriber's socket itself instead
        # of waking a writer thread per message and subscriber
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')
            self.tf_pub = (rospy.Publisher('/tf', TFMessage, queue_size=None)   # tf2_ros.TransformBroadcaster's
                           if config.publish_tf else None)
            self.pose_pub = rospy.Publisher('pose2D', Pose2D, queue_size=None) if config.publish_pose else None
            self.pose_stamped_pub = (rospy.Publisher('pose_stamped', PoseStamped, queue_size=None)
                                     if config.publish_pose_stamped else None)
            self.pose_cov_pub = (rospy.Publisher('pose_with_covariance', PoseWithCovariance, queue_size=None)
                                 if config.publish_pose_with_covariance else None)
            self.pose_cov_stamped_pub = (rospy.Publisher('pose_with_covariance_stamped', PoseWithCovarianceStamped,
                                                         queue_size=None)
                                         if config.publish_pose_with_covariance_stamped else None)
            self.odom_pub = rospy.Publisher('odom', Odometry, queue_size=None) if config.publish_odom else None
        self.diag_pub = rospy.Publisher('~diagnostics', String, queue_size=1, latch=True)
        self.imu_sub = rospy.Subscriber('imu/data', Imu, self.on_imu, queue_size=200) if config.use_imu else None
        self.odom_sub = (rospy.Subscriber(config.odom_topic, Odometry, self.on_wheel_odom, queue_size=100)
                         if config.use_odom else None)
        # ranges as a float32 array (np.frombuffer), not a tuple of Python floats
        # (buff_size: bytes per socket read, allocated for every read)
        self.scan_sub = rospy.Subscriber('scan', NumpyLaserScan, self.on_scan, queue_size=5, buff_size=2 ** 16)
        # on a wall-clock thread: a rospy.Timer's thread wakes with every /clock message under simulated time
        self.diag_thread = threading.Thread(target=self.diagnostics_loop, name='lsm_diagnostics', daemon=True)
        self.diag_thread.start()

    def warn(self, text, key=None):
        """Log a warning at most once per WARN_PERIOD [s] (wall clock) per key (default: the text)."""
        key = text if key is None else key
        now = time.monotonic()
        if now - self._warned.get(key, -np.inf) >= WARN_PERIOD:
            self._warned[key] = now
            rospy.logwarn(f'laser_scan_matcher: {text}')

    # -- inputs ----------------------------------------------------------------------------------------
    def on_imu(self, msg):
        with self.lock:
            status = self.imu.add(msg.header.stamp.to_sec(), msg.angular_velocity.z)
        if status:
            self.warn(f'IMU sample dropped or history cleared ({status})', 'imu')

    def on_wheel_odom(self, msg):
        with self.lock:
            status = self.wheel.add(msg.header.stamp.to_sec(), pose_to_array(msg.pose.pose))
        if status:
            self.warn(f'wheel odometry sample dropped or history cleared ({status})', 'wheel')

    def laser_offset(self, frame_id):
        """(laser pose (3,) in base_frame, upside down) from tf (cached: the mount is static), or None while
        unavailable."""
        if frame_id in self.laser_offsets:
            return self.laser_offsets[frame_id]
        if self.tf_listener is None:    # a new scan frame: listen again
            self.tf_listener = TfListener(self.tf_buffer)
        offset, flipped, error = lookup_mount(self.tf_buffer, self.config.base_frame, frame_id, 0.05)
        if offset is None:
            self.warn(f'no tf {self.config.base_frame} -> {frame_id!r} yet ({error}): scan skipped', 'tf')
            return None
        self.laser_offsets[frame_id] = (offset, flipped)
        # the mount is static: every /tf message from now on (this node's own odom tf among them) would be
        # received and decoded for nothing
        self.tf_listener.unregister()
        self.tf_listener = None
        rospy.loginfo('laser_scan_matcher: laser %r at (%.3f, %.3f, %.3f) in %s%s', frame_id, *offset,
                      self.config.base_frame, ', upside down: beams taken in reverse' if flipped else '')
        return offset, flipped

    def on_scan(self, msg):
        try:
            self.process(msg)
        except Exception as e:  # a node never dies on one message
            self.warn(f'scan dropped: {type(e).__name__}: {e}', 'exception')

    def process(self, msg):
        scan = scan_from_msg(msg)
        frame = msg.header.frame_id or 'laser'
        mount = self.laser_offset(frame)
        if mount is None:
            return
        offset, flipped = mount
        if flipped:
            scan = scan.upright()
        if self.odometry is None or not (offset is self.odometry_mount   # (the cached mount: same object)
                                         or np.allclose(self.odometry.base_to_laser, offset)):
            self.odometry = KeyframeOdometry(self.config, offset)
            self.odometry_mount = offset
        t = scan.stamp
        problem = scan_stamp_problem(t, rospy.get_time(), self.last_scan_stamp)
        if problem is not None:
            self.warn(f'{problem}: skipped', 'stamp')
            return
        imu_delta = odom_delta = None
        if self.last_scan_stamp is not None and t > self.last_scan_stamp:
            with self.lock:
                if self.config.use_imu:
                    imu_delta = self.imu.yaw_delta(self.last_scan_stamp, t)
                if self.config.use_odom:
                    odom_delta = self.wheel.delta(self.last_scan_stamp, t)
        self.predictions['imu'] += imu_delta is not None
        self.predictions['odom'] += odom_delta is not None
        update = self.odometry.process(scan, imu_delta, odom_delta)
        if update.status == SKIPPED:
            self.warn(f'scan at {t:.3f} s skipped: {update.reason}', 'skipped')
            return
        self.last_scan_stamp = t
        if update.status == FALLBACK:
            s = self.odometry.stats
            self.warn(f'no match ({update.reason}); prediction used. {s.fallbacks} fallbacks in {s.scans} scans',
                      'fallback')
        elif update.status in (RESET, REINITIALISED):
            self.warn(update.reason, update.status)
            if update.status == RESET:
                with self.lock:
                    self.imu.clear()
                    self.wheel.clear()
        self.publish(msg.header.stamp, update)

    # -- outputs ---------------------------------------------------------------------------------------
    def publish(self, stamp, update):
        cfg = self.config
        pose = update.pose
        if self.tf_pub is not None:
            self.tf_pub.publish(PlanarTransforms([(pose, cfg.fixed_frame, cfg.base_frame, stamp)]))
        if self.pose_pub is not None:
            self.pose_pub.publish(Pose2D(float(pose[0]), float(pose[1]), float(pose[2])))
        if self.pose_stamped_pub is not None:
            msg = PoseStamped()
            msg.header.stamp, msg.header.frame_id = stamp, cfg.fixed_frame
            msg.pose = array_to_pose(pose)
            self.pose_stamped_pub.publish(msg)
        cov36 = pose_covariance_36(update.pose_covariance, cfg)
        if self.pose_cov_pub is not None:
            self.pose_cov_pub.publish(PoseWithCovariance(array_to_pose(pose), cov36))
        if self.pose_cov_stamped_pub is not None:
            msg = PoseWithCovarianceStamped()
            msg.header.stamp, msg.header.frame_id = stamp, cfg.fixed_frame
            msg.pose = PoseWithCovariance(array_to_pose(pose), cov36)
            self.pose_cov_stamped_pub.publish(msg)
        if self.odom_pub is not None:
            twist_cov36 = covariance_3x3_to_6x6(np.minimum(update.twist_covariance, NOT_ESTIMATED),
                                                unobserved=NOT_ESTIMATED)
            self.odom_pub.publish(PlanarOdometry(cfg.fixed_frame, cfg.base_frame, stamp, pose, cov36, update.velocity,
                                                 twist_cov36))

    def diagnostics_loop(self):
        """publish_diagnostics every DIAGNOSTICS_PERIOD [s] of wall time until shutdown."""
        while not rospy.is_shutdown():
            try:
                self.publish_diagnostics()
            except rospy.ROSException:      # shutting down mid-publish
                pass
            time.sleep(DIAGNOSTICS_PERIOD)

    def publish_diagnostics(self, _event=None):
        s = self.odometry.stats if self.odometry is not None else None
        if s is None:
            self.diag_pub.publish(String('waiting for the first scan (and tf base_frame -> laser)'))
            return
        self.diag_pub.publish(String(
            f'scans={s.scans} matched={s.matched} fallbacks={s.fallbacks} degenerate={s.degenerate} '
            f'keyframes={s.keyframes} reinitialisations={s.reinitialisations} resets={s.resets} '
            f'skipped={s.skipped} imu_predictions={self.predictions["imu"]} '
            f'odom_predictions={self.predictions["odom"]} last_fallback="{s.last_fallback_reason}"'))


def main():
    use_lean_clock()
    rospy.init_node('laser_scan_matcher')
    config = load_config_or_exit(LaserScanMatcherConfig)
    unused = [name for name in ACCEPTED_WITHOUT_EFFECT if rospy.has_param('~' + name)]
    if unused:
        rospy.loginfo('laser_scan_matcher: parameters accepted without effect here: %s', ', '.join(unused))
    ScanMatcherNode(config)
    rospy.loginfo('laser_scan_matcher: %s -> %s, use_imu %s, use_odom %s (%s), constant velocity %s, '
                  'keyframes every %.2f m / %.3f rad', config.fixed_frame, config.base_frame, config.use_imu,
                  config.use_odom, config.odom_topic, config.use_vel, config.kf_dist_linear,
                  config.kf_dist_angular)
    rospy.spin()
