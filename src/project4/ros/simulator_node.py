"""simulator: the Box2D racecar world as a ROS node, and the clock source of the system.

Loads the map itself from ~map_file (project4.maps.load_map; it does not wait for /map) and steps
project4.sim.simulator.Simulator at ~physics_rate, paced to ~real_time_factor of wall time (0 = as fast as
possible). Parameters: project4.sim.config.SimulatorConfig (private namespace).

Speed: every /clock message goes to every node of the system (each a rospy connection: a write here, a
read and a callback there), so /clock is published at ~clock_rate (100 Hz of sim time by default; the 60 Hz
main loop's rospy.Rate still keeps its rate on average) plus on every step that publishes a message, not on
every physics step (project4.sim.simulator.ClockSchedule). With ~publish_queue_size 0 (default) the
high-rate topics (/clock, scan, imu, wheel_encoders, ground_truth/odom) publish synchronously: publish()
writes to each subscriber's socket itself instead of handing the bytes to a writer thread per connection
(rospy's queue_size > 0: a thread switch per message and connection, which halved the achievable rate). A
subscriber that stops reading then slows the simulator instead of losing messages. Messages are built once
and only their changing fields are refilled (rospy serializes a message inside publish(), so reuse is safe).

Lockstep (~sync_topic, off by default): faster than real time, a node that cannot keep up (the scan matcher
on a loaded machine) falls behind, and everything downstream of it (tf odom -> base_link, AMCL, the driving)
degrades. With ~sync_topic set (e.g. odom: one message per scan the scan matcher processed, stamped with the
scan's time) the simulator does not step more than ~sync_lead [s] of sim time past the newest stamp on it, so
the simulation slows to its slowest consumer instead; it stops waiting after ~sync_timeout [s] of wall time
(a warning), and waits only once that topic has delivered its first message. Several topics (separated by
spaces) are each waited for in that way: the simulator steps only as fast as the slowest of them.

Two stacks on one master: one simulator publishes /clock, every other one follows it (~publish_clock false);
CLOCK_NOTES below gives the design (docs/nodes/simulator.md shows it).

Topics are relative names (in the node's namespace: a launch file's `<group ns="car1">` gives /car1/scan),
except /clock. Subscribes: vesc/high_level/ackermann_cmd_mux/input/nav_0 (ackermann_msgs/AckermannDriveStamped;
the arrival time in sim time is the command's age reference; commands beyond the car's limits are clamped; one
publisher drives at a time, as one input of a command mux: while its last command is younger than ~cmd_timeout
another publisher's commands are dropped, with a throttled warning), ~teleport (geometry_msgs/Pose2D, map
frame), ~lidar_blackout (std_msgs/Float64: the lidar publishes no scan for this many seconds of sim time, a
fault to test the consumers against; the lockstep does not wait meanwhile), /clock when following it. Service: ~reset (std_srvs/Empty): back to the start pose at rest.
Publishes: /clock (see Speed), scan (sensor_msgs/LaserScan, frame ~laser_frame; +inf = no return),
wheel_encoders (sensor_msgs/JointState rear_left_wheel, rear_right_wheel), imu (sensor_msgs/Imu, frame
~base_frame, no orientation), ground_truth/odom (nav_msgs/Odometry ~map_frame -> ~base_frame, evaluation only),
ground_truth/path (nav_msgs/Path, latched, ~path_publish_rate), ~footprint (PolygonStamped in ~base_frame),
~collisions (std_msgs/UInt32 running count, latched, on change and at 1 Hz), and with ~publish_odom_tf the
ideal tf ~odom_frame -> ~base_frame (odom frame == map frame); the static tf ~base_frame -> ~laser_frame
(laser_x, laser_y, laser_z: where the scans are taken). Every stamp is the simulator's own time.

Depth camera (~publish_camera; parameters ~camera/<name> of project4.sim.depth_camera.DepthCameraConfig, at
~camera/rate), topics as a ROS RGB-D driver's with depth registered to colour (one optical frame):
camera/depth/image_raw (32FC1 [m], NaN = no reading), camera/color/image_raw (rgb8), camera/color/camera_info
and camera/depth/camera_info (the same intrinsics), all in frame ~optical_frame; ground_truth/camera/labels
(mono8: 0 none, 1 floor, 2 wall; evaluation only); static tf ~base_frame -> ~camera_frame -> ~optical_frame.
The floor texture is ~camera/floor_texture, else the map YAML's `floor_texture` field, else plain tiles.
"""
import math
import struct
import threading
import time
import warnings

import numpy as np
import rospy
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Point32, Pose2D, PolygonStamped, PoseStamped, TransformStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, LaserScan
from std_msgs.msg import Float64, UInt32
from std_srvs.srv import Empty, EmptyResponse

from project4.maps import MapError, load_map
from project4.ros.camera_conversions import array_to_image, camera_info, matrix_to_transform
from project4.ros.conversions import array_to_pose, array_to_transform
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.throttle import ThrottledLog
from project4.sim.config import SimulatorConfig
from project4.sim.depth_camera import DepthCameraConfig, resolve_floor_texture
from project4.sim.sensors import WHEEL_NAMES
from project4.sim.simulator import (CameraReading, ClockSchedule, Collision, EncoderReading, GroundTruth,
                                    ImuReading, LidarReading, Simulator)

CMD_TOPIC = 'vesc/high_level/ackermann_cmd_mux/input/nav_0'
CLOCK_TOPIC = '/clock'  # global in ROS 1: one per master
WARN_PERIOD = 5.0  # [s] between repeats of one warning
CLOCK_NOTES = (
    'Two stacks on one master: ROS 1 has one `/clock`, so one simulator publishes it (`~publish_clock` true, '
    'the default) and every other one sets `~publish_clock` false and follows it: it takes physics step k once '
    '`/clock` has reached k / `~physics_rate` (it first catches up silently to the first `/clock` it reads; the '
    'car is at rest until then), so its stamps lie on the same time grid and never ahead of the clock, and its '
    '`~real_time_factor` is unused. The clock\'s simulator lists every stack\'s odometry in `~sync_topic` '
    '(e.g. `odom /car2/odom`), so the shared clock runs at the pace of the slowest stack. Topics are relative '
    'names (a launch file\'s `<group ns="car1">` gives `/car1/scan`), except `/clock`; frames are parameters '
    '(`~base_frame` ... `car1/base_link`).')
PATH_MIN_STEP = 0.1  # [m] between poses kept in /ground_truth/path
PATH_MAX_POSES = 5000  # the oldest are dropped (keeps serialisation cheap)


INTERFACE = NodeInterface(
    executable='simulator',
    summary='The Box2D racecar in the walls of a map, with lidar, wheel encoders and IMU; the clock of the system.',
    usage='rosrun project4 simulator _map_file:=maps/mymap.yaml   (with /use_sim_time true)',
    notes=CLOCK_NOTES,
    config=SimulatorConfig,
    sub_configs=(('camera', DepthCameraConfig),),
    subscribes=(
        Topic(CMD_TOPIC, 'ackermann_msgs/AckermannDriveStamped', 'drive commands (stale after ~cmd_timeout; '
              "clamped to the car's limits; while one publisher's are fresh, another's are dropped)"),
        Topic('~teleport', 'geometry_msgs/Pose2D', 'move the car to this pose (map frame), at rest'),
        Topic('~lidar_blackout', 'std_msgs/Float64', 'no scan for this many seconds of sim time (a fault to test '
              'the consumers; the lockstep does not wait meanwhile)'),
        Topic('', 'any', 'lockstep: stamped topics (separated by spaces) the slowest consumers publish per input',
              when='~sync_topic', param='sync_topic'),
        Topic(CLOCK_TOPIC, 'rosgraph_msgs/Clock', "another simulator's clock, followed step by step",
              when='~publish_clock false'),
    ),
    publishes=(
        Topic(CLOCK_TOPIC, 'rosgraph_msgs/Clock', 'simulated time, at least ~clock_rate Hz', when='~publish_clock'),
        Topic('scan', 'sensor_msgs/LaserScan', 'the lidar, frame ~laser_frame (+inf: no return)'),
        Topic('wheel_encoders', 'sensor_msgs/JointState', 'rear wheel angles [rad] (quantized to ticks) and rates'),
        Topic('imu', 'sensor_msgs/Imu', 'yaw rate and accelerations, frame ~base_frame, no orientation'),
        Topic('ground_truth/odom', 'nav_msgs/Odometry', 'the true pose ~map_frame -> ~base_frame (evaluation only)'),
        Topic('ground_truth/path', 'nav_msgs/Path', 'latched: the true path, ~path_publish_rate Hz'),
        Topic('~footprint', 'geometry_msgs/PolygonStamped', 'latched: the collision box in ~base_frame'),
        Topic('~collisions', 'std_msgs/UInt32', 'latched: running count of collisions'),
        Topic('camera/depth/image_raw', 'sensor_msgs/Image', 'depth (32FC1 [m], NaN: nothing in range), frame '
              '~optical_frame, ~camera/rate Hz', when='~publish_camera'),
        Topic('camera/color/image_raw', 'sensor_msgs/Image', 'colour (rgb8), registered to the depth',
              when='~publish_camera'),
        Topic('camera/color/camera_info', 'sensor_msgs/CameraInfo', 'the pinhole intrinsics', when='~publish_camera'),
        Topic('camera/depth/camera_info', 'sensor_msgs/CameraInfo', 'the same intrinsics', when='~publish_camera'),
        Topic('ground_truth/camera/labels', 'sensor_msgs/Image', 'mono8 per pixel: 0 none, 1 floor, 2 wall '
              '(evaluation only)', when='~publish_camera'),
    ),
    services=(Topic('~reset', 'std_srvs/Empty', 'back to the start pose at rest'),),
    tf_broadcasts=(Transform('~base_frame', '~laser_frame', 'the lidar mount (~laser_x, ~laser_y, ~laser_z)',
                             static=True),
                   Transform('~odom_frame', '~base_frame', 'ideal odometry (odom frame == map frame)',
                             when='~publish_odom_tf'),
                   Transform('~base_frame', '~camera_frame', 'the depth camera mount (~camera/camera_x, _y, _z, '
                             '_pitch)', static=True, when='~publish_camera'),
                   Transform('~camera_frame', '~optical_frame', 'the optical frame (z forward, x right, y down)',
                             static=True, when='~publish_camera')),
)


class SimulatorNode:
    """Wires a Simulator to topics; `run()` is the stepping loop (callbacks only queue under a lock)."""

    def __init__(self, config: SimulatorConfig, occupancy_map, rng, camera_config=None, floor_texture=None):
        self.config = config
        self._warn = ThrottledLog('simulator', WARN_PERIOD)
        self.sim = Simulator(config, occupancy_map, rng, camera_config, floor_texture)
        self.lock = threading.Lock()
        queue = config.publish_queue_size or None  # None: rospy's synchronous publishing
        with warnings.catch_warnings():  # rospy warns about queue_size None; here it is chosen (see Speed)
            warnings.simplefilter('ignore')
            self.clock_pub = rospy.Publisher(CLOCK_TOPIC, Clock, queue_size=queue) if config.publish_clock else None
            self.scan_pub = rospy.Publisher('scan', LaserScan, queue_size=queue)
            self.encoder_pub = rospy.Publisher('wheel_encoders', JointState, queue_size=queue)
            self.imu_pub = rospy.Publisher('imu', Imu, queue_size=queue)
            self.truth_pub = rospy.Publisher('ground_truth/odom', Odometry, queue_size=queue)
            if self.sim.camera is not None:
                self.depth_pub = rospy.Publisher('camera/depth/image_raw', Image, queue_size=queue)
                self.color_pub = rospy.Publisher('camera/color/image_raw', Image, queue_size=queue)
                self.color_info_pub = rospy.Publisher('camera/color/camera_info', CameraInfo, queue_size=queue)
                self.depth_info_pub = rospy.Publisher('camera/depth/camera_info', CameraInfo, queue_size=queue)
                self.labels_pub = rospy.Publisher('ground_truth/camera/labels', Image, queue_size=queue)
        self.path_pub = rospy.Publisher('ground_truth/path', Path, queue_size=1, latch=True)
        self.footprint_pub = rospy.Publisher('~footprint', PolygonStamped, queue_size=1, latch=True)
        self.collision_pub = rospy.Publisher('~collisions', UInt32, queue_size=10, latch=True)
        self.tf = tf2_ros.TransformBroadcaster() if config.publish_odom_tf else None
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        mounts = [self._laser_mount()]
        if self.sim.camera is not None:
            cam = self.sim.camera.config
            link = cam.link_to_base()
            mounts.append(matrix_to_transform(link, config.base_frame, config.camera_frame))
            mounts.append(matrix_to_transform(np.linalg.inv(link) @ cam.optical_to_base(), config.camera_frame,
                                              config.optical_frame))
            self._images = {name: Image() for name in ('depth', 'color', 'labels')}
            self._info_msg = camera_info(self.sim.camera.camera, config.optical_frame)
        self.static_tf.sendTransform(mounts)  # one latched message: a second call would replace the first
        self.path = Path()
        self.path.header.frame_id = config.map_frame
        self._clock_msg = Clock()
        self._scan_msg = self._make_scan_msg()
        self._imu_msg = self._make_imu_msg()
        self._encoder_msg = JointState(name=list(WHEEL_NAMES))
        self._truth_msg = Odometry()
        self._truth_msg.header.frame_id, self._truth_msg.child_frame_id = config.map_frame, config.base_frame
        self.next_path_time = 0.0
        self.next_status_time = 0.0
        self.sync = threading.Condition()  # guards the stamps below (sync topics and the followed clock)
        self.sync_stamps = {}  # {~sync_topic name: [s] its newest stamp}, from its first message on
        self.sync_stale = set()  # the topics that timed out: not waited for until they publish again
        self.sync_subs = [rospy.Subscriber(topic, rospy.AnyMsg, self.on_sync, callback_args=topic, queue_size=10)
                          for topic in config.sync_topic.split()]
        self.clock_now = None  # [s] the newest /clock read (following another simulator's clock)
        self.clock_sub = (rospy.Subscriber(CLOCK_TOPIC, Clock, self.on_clock, queue_size=10)
                          if not config.publish_clock else None)
        self.driver = None              # (callerid, sim time [s] of its last command) of the publisher driving
        self.cmd_sub = rospy.Subscriber(CMD_TOPIC, AckermannDriveStamped, self.on_command, queue_size=10)
        self.teleport_sub = rospy.Subscriber('~teleport', Pose2D, self.on_teleport, queue_size=10)
        self.blackout_until = -np.inf   # [s sim time] no scans before then (~lidar_blackout)
        self.blackout_sub = rospy.Subscriber('~lidar_blackout', Float64, self.on_lidar_blackout, queue_size=2)
        self.reset_srv = rospy.Service('~reset', Empty, self.on_reset)
        rospy.loginfo(f'simulator: {len(self.sim.walls.rects)} wall rectangles, {self.sim.caster.num_segments} '
                      f'lidar segments; start {tuple(self.sim.start_pose)}; real_time_factor '
                      f'{config.real_time_factor:g}')

    def warn(self, text, key):
        """A warning, throttled to one per WARN_PERIOD [s] per key (the kind of message: texts carry numbers)."""
        self._warn(text, key)

    # ---- callbacks (any thread)
    def on_command(self, msg):
        d = msg.drive
        caller = msg._connection_header.get('callerid', '') if hasattr(msg, '_connection_header') else ''
        with self.lock:
            now = self.sim.time
            if self.driver is not None and caller != self.driver[0] and now - self.driver[1] < self.config.cmd_timeout:
                other = self.driver[0]
                result = None
            else:
                result = self.sim.command(d.speed, d.steering_angle, d.acceleration, d.steering_angle_velocity)
                if result.accepted:
                    self.driver = (caller, now)
        if result is None:
            self.warn(f'drive command from {caller} dropped: {other} drives (its last command is younger than '
                      f'cmd_timeout {self.config.cmd_timeout:g} s)', 'command_other')
            return
        if result.warning:
            self.warn(result.warning, 'command_clamped' if result.accepted else 'command_dropped')

    def on_sync(self, msg, topic):
        """A raw message on a ~sync_topic topic: its Header (seq, stamp secs, nsecs) opens the serialized bytes."""
        try:
            _, secs, nsecs = struct.unpack_from('<3I', msg._buff, 0)
        except struct.error:
            self.warn(f'{topic}: message too short for a Header: ignored', 'sync_header')
            return
        with self.sync:
            stamp = secs + 1e-9 * nsecs
            if topic not in self.sync_stamps or stamp > self.sync_stamps[topic]:
                self.sync_stamps[topic] = stamp
                self.sync_stale.discard(topic)
                self.sync.notify_all()

    def _slowest_consumer(self):
        """(topic, stamp [s]) of the sync topic with the oldest newest stamp, among those waited for; None if
        none (caller holds self.sync)."""
        waited = [(stamp, topic) for topic, stamp in self.sync_stamps.items() if topic not in self.sync_stale]
        return min(waited)[::-1] if waited else None

    def wait_for_consumer(self, t_next):
        """Lockstep: block (wall) until t_next [s] is within sync_lead of every sync topic's newest stamp, at
        most sync_timeout for each topic that holds it back."""
        c = self.config
        with self.sync:
            deadline, holding = None, None
            while not rospy.is_shutdown():
                slowest = self._slowest_consumer()
                if (slowest is None or t_next <= slowest[1] + c.sync_lead
                        or t_next < self.blackout_until + c.sync_lead):   # no scans: the consumers have nothing to do
                    return
                if slowest[0] != holding:
                    deadline, holding = time.monotonic() + c.sync_timeout, slowest[0]
                left = deadline - time.monotonic()
                if left <= 0:
                    self.warn(f'{holding} stuck at {slowest[1]:.3f} s (sim time {t_next:.3f} s): not waiting '
                              f'longer than sync_timeout {c.sync_timeout:g} s', 'sync_timeout')
                    self.sync_stale.add(holding)  # waited for again once it publishes again
                    continue
                self.sync.wait(min(left, 0.1))

    def on_clock(self, msg):
        """/clock of the simulator that publishes it (~publish_clock false): the time this one may step to."""
        t = msg.clock.to_sec()
        with self.sync:
            if self.clock_now is not None and t < self.clock_now:
                self.warn(f'/clock went back from {self.clock_now:.3f} s to {t:.3f} s: this simulator waits until '
                          f'it passes {self.sim.time:.3f} s again', 'clock_back')
            self.clock_now = t
            self.sync.notify_all()

    def wait_for_clock(self, t_next):
        """Following /clock: block (wall) until the clock has reached t_next [s]; the first reading also
        returns (the caller catches up to it)."""
        with self.sync:
            while not rospy.is_shutdown() and (self.clock_now is None or t_next > self.clock_now + 1e-9):
                self.sync.wait(0.1)
            return self.clock_now

    def on_lidar_blackout(self, msg):
        duration = float(msg.data)
        if not (np.isfinite(duration) and duration >= 0.0):
            self.warn(f'lidar_blackout of {duration!r} s refused: a duration is finite and >= 0', 'blackout')
            return
        with self.lock:
            self.blackout_until = self.sim.time + duration
        rospy.logwarn(f'simulator: lidar silent for {duration:g} s (lidar_blackout)')

    def on_teleport(self, msg):
        with self.lock:
            ok = self.sim.teleport((msg.x, msg.y, msg.theta))
            if ok:
                self.path.poses = []
        if ok:
            rospy.loginfo(f'simulator: teleported to ({msg.x:.2f}, {msg.y:.2f}, {msg.theta:.2f})')
        else:
            self.warn(f'teleport to ({msg.x}, {msg.y}, {msg.theta}) refused: not finite or the car would '
                      f'overlap a wall', 'teleport')

    def on_reset(self, _request):
        with self.lock:
            self.sim.reset()
            self.path.poses = []
        rospy.loginfo('simulator: reset to the start pose')
        return EmptyResponse()

    # ---- publishing (one message object per topic, refilled)
    def _laser_mount(self):
        """Static tf base_link -> laser: where the simulated lidar's scans are taken (laser_x/y/z)."""
        c = self.sim.config
        msg = TransformStamped()
        msg.header.frame_id, msg.child_frame_id = c.base_frame, c.laser_frame
        msg.transform.translation.x, msg.transform.translation.y = c.laser_x, c.laser_y
        msg.transform.translation.z = c.laser_z
        msg.transform.rotation.w = 1.0
        return msg

    def _make_scan_msg(self):
        c = self.config
        msg = LaserScan()
        msg.header.frame_id = c.laser_frame
        msg.angle_min, msg.angle_max = c.angle_min, c.angle_max
        msg.angle_increment = self.sim.lidar.model.angle_increment
        msg.time_increment = 0.0  # the whole scan is taken at the stamp
        msg.scan_time = 1.0 / c.scan_rate
        msg.range_min, msg.range_max = c.range_min, c.range_max
        return msg

    def _make_imu_msg(self):
        c = self.config
        msg = Imu()
        msg.header.frame_id = c.base_frame
        msg.orientation.w = 1.0
        msg.orientation_covariance[0] = -1.0  # no orientation estimate
        msg.angular_velocity_covariance[8] = c.imu_gyro_noise_std ** 2
        var = c.imu_accel_noise_std ** 2
        msg.linear_acceleration_covariance[0] = msg.linear_acceleration_covariance[4] = var
        msg.linear_acceleration_covariance[8] = var
        return msg

    def publish_scan(self, e: LidarReading, stamp):
        if e.stamp < self.blackout_until:
            return
        msg = self._scan_msg
        msg.header.stamp = stamp
        msg.ranges = e.ranges.tolist()
        self.scan_pub.publish(msg)

    def publish_encoders(self, e: EncoderReading, stamp):
        msg = self._encoder_msg
        msg.header.stamp = stamp
        msg.position = e.position.tolist()
        msg.velocity = e.velocity.tolist()
        self.encoder_pub.publish(msg)

    def publish_imu(self, e: ImuReading, stamp):
        msg = self._imu_msg
        msg.header.stamp = stamp
        msg.angular_velocity.z = float(e.angular_velocity_z)
        a = msg.linear_acceleration
        a.x, a.y, a.z = (float(v) for v in e.linear_acceleration)
        self.imu_pub.publish(msg)

    def publish_truth(self, e: GroundTruth, stamp):
        msg = self._truth_msg
        msg.header.stamp = stamp
        msg.pose.pose = array_to_pose(e.pose)
        msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(e.twist[0]), float(e.twist[1])
        msg.twist.twist.angular.z = float(e.twist[2])
        self.truth_pub.publish(msg)
        if self.tf is not None:
            self.tf.sendTransform(array_to_transform(e.pose, self.config.odom_frame, self.config.base_frame, stamp))
        poses = self.path.poses
        if not poses or math.hypot(poses[-1].pose.position.x - e.pose[0],
                                   poses[-1].pose.position.y - e.pose[1]) >= PATH_MIN_STEP:
            p = PoseStamped()
            p.header.stamp, p.header.frame_id = stamp, self.config.map_frame
            p.pose = array_to_pose(e.pose)
            poses.append(p)
            if len(poses) > PATH_MAX_POSES:
                del poses[:len(poses) - PATH_MAX_POSES]

    def publish_camera(self, e: CameraReading, stamp):
        f, m, optical = e.frame, self._images, self.config.optical_frame
        self.depth_pub.publish(array_to_image(f.depth, '32FC1', stamp, optical, m['depth']))
        self.color_pub.publish(array_to_image(f.rgb, 'rgb8', stamp, optical, m['color']))
        self._info_msg.header.stamp = stamp
        self.color_info_pub.publish(self._info_msg)
        self.depth_info_pub.publish(self._info_msg)
        self.labels_pub.publish(array_to_image(f.labels, 'mono8', stamp, optical, m['labels']))

    def publish_collision(self, e: Collision, stamp):
        rospy.logwarn(f'simulator: collision #{e.count} at ({e.position[0]:.2f}, {e.position[1]:.2f}) '
                      f't={e.stamp:.2f} s')
        self.collision_pub.publish(UInt32(e.count))

    def status_due(self, t):
        """Whether publish_status publishes at sim time t [s]."""
        return t >= self.next_status_time or t >= self.next_path_time

    def publish_status(self, t, stamp):
        """1 Hz: collision count and footprint; path at ~path_publish_rate."""
        if t >= self.next_status_time:
            self.next_status_time = t + 1.0
            self.collision_pub.publish(UInt32(self.sim.collisions))
            msg = PolygonStamped()
            msg.header.stamp, msg.header.frame_id = stamp, self.config.base_frame
            msg.polygon.points = [Point32(float(x), float(y), 0.0) for x, y in self.sim.car.footprint()]
            self.footprint_pub.publish(msg)
        if t >= self.next_path_time:
            self.next_path_time = t + 1.0 / self.config.path_publish_rate
            self.path.header.stamp = stamp
            self.path_pub.publish(self.path)

    def catch_up(self, t):
        """Following /clock: step silently (the car at rest, nothing published) to the first clock reading t [s]."""
        if t is None:
            return
        with self.lock:
            while self.sim.time + self.sim.dt <= t + 1e-9:
                self.sim.step()
        rospy.loginfo(f'simulator: following /clock from {self.sim.time:.3f} s')

    def run(self):
        """Step, publish and pace until shutdown (following /clock when ~publish_clock is false)."""
        handlers = {LidarReading: self.publish_scan, EncoderReading: self.publish_encoders,
                    ImuReading: self.publish_imu, GroundTruth: self.publish_truth, Collision: self.publish_collision,
                    CameraReading: self.publish_camera}
        following = self.clock_pub is None
        rtf = 0.0 if following else self.config.real_time_factor  # a follower is paced by the clock it reads
        clock = ClockSchedule(self.config.clock_rate, self.config.physics_rate)
        if following:
            self.catch_up(self.wait_for_clock(self.sim.time + self.sim.dt))
        wall0, sim0 = time.monotonic(), self.sim.time
        while not rospy.is_shutdown():
            if self.sync_subs:
                self.wait_for_consumer(self.sim.time + self.sim.dt)
            if following:
                self.wait_for_clock(self.sim.time + self.sim.dt)
            with self.lock:
                events = self.sim.step()
                t = self.sim.time
                k = self.sim.step_count
            status = self.status_due(t)
            published = clock.due(k, bool(events) or status)
            if published:
                stamp = rospy.Time(0, int(round(k * 1e9 / self.config.physics_rate)))  # exact for 200 Hz
                try:
                    if not following:
                        self._clock_msg.clock = stamp
                        self.clock_pub.publish(self._clock_msg)
                    for e in events:
                        handlers[type(e)](e, stamp)
                    if status:
                        self.publish_status(t, stamp)
                except rospy.ROSException as err:  # shutting down mid-publish
                    if rospy.is_shutdown():
                        break
                    self.warn(f'publish failed: {err}', 'publish')
            if rtf > 0 and published:
                # paced on the steps that publish: the steps between them are not observable
                delay = wall0 + (t - sim0) / rtf - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.5:
                    self.warn(f'cannot keep real_time_factor {rtf:g}: running as fast as possible', 'real_time')
                    wall0, sim0 = time.monotonic(), t


def main():
    rospy.init_node('simulator')
    config = load_config_or_exit(SimulatorConfig, known=INTERFACE.extra_parameter_names())
    if not config.map_file:
        rospy.logfatal('simulator: parameter ~map_file (map_server YAML) is required')
        raise SystemExit(2)
    try:
        occupancy_map = load_map(config.map_file)
    except MapError as e:
        rospy.logfatal(f'simulator: {e}')
        raise SystemExit(2)
    camera_config = texture = None
    if config.publish_camera:
        camera_config = load_config_or_exit(DepthCameraConfig, ns='~camera/')
        try:
            texture = resolve_floor_texture(camera_config.floor_texture, config.map_file, occupancy_map)
        except MapError as e:
            rospy.logfatal(f'simulator: camera floor texture: {e}')
            raise SystemExit(2)
    rng = np.random.default_rng(None if config.random_seed < 0 else config.random_seed)
    try:
        node = SimulatorNode(config, occupancy_map, rng, camera_config, texture)
    except ValueError as e:  # a camera rate above physics_rate
        rospy.logfatal(f'simulator: {e}')
        raise SystemExit(2)
    if not rospy.get_param('/use_sim_time', False):
        rospy.logwarn('simulator: /use_sim_time is not true; other nodes will not follow the simulated /clock')
    node.run()
