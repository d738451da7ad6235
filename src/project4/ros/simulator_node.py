"""simulator: the Box2D racecar world as a ROS node, and the clock source of the system.

Loads the map itself from ~map_file (project4.maps.load_map; it does not wait for /map) and steps
project4.sim.simulator.Simulator at ~physics_rate, paced to ~real_time_factor of wall time (0 = as fast as
possible). Parameters: project4.sim.config.SimulatorConfig (private namespace).

Subscribes: /vesc/high_level/ackermann_cmd_mux/input/nav_0 (ackermann_msgs/AckermannDriveStamped; the
arrival time in sim time is the command's age reference), ~teleport (geometry_msgs/Pose2D, map frame).
Service: ~reset (std_srvs/Empty): back to the start pose at rest.
Publishes: /clock (every physics step), /scan (sensor_msgs/LaserScan, frame laser; +inf = no return),
/wheel_encoders (sensor_msgs/JointState rear_left_wheel, rear_right_wheel), /imu (sensor_msgs/Imu, frame
base_link, no orientation), /ground_truth/odom (nav_msgs/Odometry map -> base_link, evaluation only),
/ground_truth/path (nav_msgs/Path, latched, ~path_publish_rate), ~footprint (PolygonStamped in base_link),
~collisions (std_msgs/UInt32 running count, latched, on change and at 1 Hz), and with ~publish_odom_tf the
ideal tf odom -> base_link (odom frame == map frame). Every stamp is the simulator's own time.
"""
import math
import threading
import time

import numpy as np
import rospy
import tf2_ros
from ackermann_msgs.msg import AckermannDriveStamped
from geometry_msgs.msg import Point32, Pose2D, PolygonStamped, PoseStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import UInt32
from std_srvs.srv import Empty, EmptyResponse

from project4.maps import MapError, load_map
from project4.ros.conversions import array_to_pose, array_to_transform
from project4.ros.params import load_config_or_exit
from project4.ros.throttle import ThrottledLog
from project4.sim.config import SimulatorConfig
from project4.sim.sensors import WHEEL_NAMES
from project4.sim.simulator import Collision, EncoderReading, GroundTruth, ImuReading, Scan, Simulator

MAP_FRAME, ODOM_FRAME, BASE_FRAME, LASER_FRAME = 'map', 'odom', 'base_link', 'laser'
CMD_TOPIC = '/vesc/high_level/ackermann_cmd_mux/input/nav_0'
WARN_PERIOD = 5.0  # [s] between repeats of one warning
PATH_MIN_STEP = 0.1  # [m] between poses kept in /ground_truth/path
PATH_MAX_POSES = 5000  # the oldest are dropped (keeps serialisation cheap)


class SimulatorNode:
    """Wires a Simulator to topics; `run()` is the stepping loop (callbacks only queue under a lock)."""

    def __init__(self, config: SimulatorConfig, occupancy_map, rng):
        self.config = config
        self._warn = ThrottledLog('simulator', WARN_PERIOD)
        self.sim = Simulator(config, occupancy_map, rng)
        self.lock = threading.Lock()
        self.clock_pub = rospy.Publisher('/clock', Clock, queue_size=10)
        self.scan_pub = rospy.Publisher('scan', LaserScan, queue_size=10)
        self.encoder_pub = rospy.Publisher('wheel_encoders', JointState, queue_size=50)
        self.imu_pub = rospy.Publisher('imu', Imu, queue_size=100)
        self.truth_pub = rospy.Publisher('ground_truth/odom', Odometry, queue_size=50)
        self.path_pub = rospy.Publisher('ground_truth/path', Path, queue_size=1, latch=True)
        self.footprint_pub = rospy.Publisher('~footprint', PolygonStamped, queue_size=1, latch=True)
        self.collision_pub = rospy.Publisher('~collisions', UInt32, queue_size=10, latch=True)
        self.tf = tf2_ros.TransformBroadcaster() if config.publish_odom_tf else None
        self.path = Path()
        self.path.header.frame_id = MAP_FRAME
        self.next_path_time = 0.0
        self.next_status_time = 0.0
        self.cmd_sub = rospy.Subscriber(CMD_TOPIC, AckermannDriveStamped, self.on_command, queue_size=10)
        self.teleport_sub = rospy.Subscriber('~teleport', Pose2D, self.on_teleport, queue_size=10)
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
        with self.lock:
            result = self.sim.command(d.speed, d.steering_angle, d.acceleration, d.steering_angle_velocity)
        if result.warning:
            self.warn(result.warning, 'command_clamped' if result.accepted else 'command_dropped')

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

    # ---- publishing
    def publish_scan(self, e: Scan, stamp):
        c = self.config
        msg = LaserScan()
        msg.header.stamp, msg.header.frame_id = stamp, LASER_FRAME
        msg.angle_min, msg.angle_max = c.angle_min, c.angle_max
        msg.angle_increment = self.sim.lidar.model.angle_increment
        msg.time_increment = 0.0  # the whole scan is taken at the stamp
        msg.scan_time = 1.0 / c.scan_rate
        msg.range_min, msg.range_max = c.range_min, c.range_max
        msg.ranges = e.ranges.tolist()
        self.scan_pub.publish(msg)

    def publish_encoders(self, e: EncoderReading, stamp):
        msg = JointState()
        msg.header.stamp = stamp
        msg.name = list(WHEEL_NAMES)
        msg.position = e.position.tolist()
        msg.velocity = e.velocity.tolist()
        self.encoder_pub.publish(msg)

    def publish_imu(self, e: ImuReading, stamp):
        c = self.config
        msg = Imu()
        msg.header.stamp, msg.header.frame_id = stamp, BASE_FRAME
        msg.orientation.w = 1.0
        msg.orientation_covariance[0] = -1.0  # no orientation estimate
        msg.angular_velocity.z = float(e.angular_velocity_z)
        msg.angular_velocity_covariance[8] = c.imu_gyro_noise_std ** 2
        a = e.linear_acceleration
        msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = (float(v) for v in a)
        var = c.imu_accel_noise_std ** 2
        msg.linear_acceleration_covariance[0] = msg.linear_acceleration_covariance[4] = var
        msg.linear_acceleration_covariance[8] = var
        self.imu_pub.publish(msg)

    def publish_truth(self, e: GroundTruth, stamp):
        msg = Odometry()
        msg.header.stamp, msg.header.frame_id = stamp, MAP_FRAME
        msg.child_frame_id = BASE_FRAME
        msg.pose.pose = array_to_pose(e.pose)
        msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(e.twist[0]), float(e.twist[1])
        msg.twist.twist.angular.z = float(e.twist[2])
        self.truth_pub.publish(msg)
        if self.tf is not None:
            self.tf.sendTransform(array_to_transform(e.pose, ODOM_FRAME, BASE_FRAME, stamp))
        poses = self.path.poses
        if not poses or math.hypot(poses[-1].pose.position.x - e.pose[0],
                                   poses[-1].pose.position.y - e.pose[1]) >= PATH_MIN_STEP:
            p = PoseStamped()
            p.header.stamp, p.header.frame_id = stamp, MAP_FRAME
            p.pose = array_to_pose(e.pose)
            poses.append(p)
            if len(poses) > PATH_MAX_POSES:
                del poses[:len(poses) - PATH_MAX_POSES]

    def publish_collision(self, e: Collision, stamp):
        rospy.logwarn(f'simulator: collision #{e.count} at ({e.position[0]:.2f}, {e.position[1]:.2f}) '
                      f't={e.stamp:.2f} s')
        self.collision_pub.publish(UInt32(e.count))

    def publish_status(self, t, stamp):
        """1 Hz: collision count and footprint; path at ~path_publish_rate."""
        if t >= self.next_status_time:
            self.next_status_time = t + 1.0
            self.collision_pub.publish(UInt32(self.sim.collisions))
            msg = PolygonStamped()
            msg.header.stamp, msg.header.frame_id = stamp, BASE_FRAME
            msg.polygon.points = [Point32(float(x), float(y), 0.0) for x, y in self.sim.car.footprint()]
            self.footprint_pub.publish(msg)
        if t >= self.next_path_time:
            self.next_path_time = t + 1.0 / self.config.path_publish_rate
            self.path.header.stamp = stamp
            self.path_pub.publish(self.path)

    def run(self):
        """Step, publish and pace until shutdown."""
        handlers = {Scan: self.publish_scan, EncoderReading: self.publish_encoders, ImuReading: self.publish_imu,
                    GroundTruth: self.publish_truth, Collision: self.publish_collision}
        rtf = self.config.real_time_factor
        wall0, sim0 = time.monotonic(), self.sim.time
        while not rospy.is_shutdown():
            with self.lock:
                events = self.sim.step()
                t = self.sim.time
                k = self.sim.step_count
            stamp = rospy.Time(0, int(round(k * 1e9 / self.config.physics_rate)))  # exact for 200 Hz
            try:
                self.clock_pub.publish(Clock(stamp))
                for e in events:
                    handlers[type(e)](e, stamp)
                self.publish_status(t, stamp)
            except rospy.ROSException as err:  # shutting down mid-publish
                if rospy.is_shutdown():
                    break
                self.warn(f'publish failed: {err}', 'publish')
            if rtf > 0:
                delay = wall0 + (t - sim0) / rtf - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -0.5:
                    self.warn(f'cannot keep real_time_factor {rtf:g}: running as fast as possible', 'real_time')
                    wall0, sim0 = time.monotonic(), t


def main():
    rospy.init_node('simulator')
    config = load_config_or_exit(SimulatorConfig)
    if not config.map_file:
        rospy.logfatal('simulator: parameter ~map_file (map_server YAML) is required')
        raise SystemExit(2)
    try:
        occupancy_map = load_map(config.map_file)
    except MapError as e:
        rospy.logfatal(f'simulator: {e}')
        raise SystemExit(2)
    rng = np.random.default_rng(None if config.random_seed < 0 else config.random_seed)
    node = SimulatorNode(config, occupancy_map, rng)
    if not rospy.get_param('/use_sim_time', False):
        rospy.logwarn('simulator: /use_sim_time is not true; other nodes will not follow the simulated /clock')
    node.run()
