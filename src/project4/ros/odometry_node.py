"""odometry: wheel-encoder (+ gyro) dead reckoning, an alternative odom source to the scan matcher.

Subscribes wheel_encoders (sensor_msgs/JointState: cumulative wheel angles [rad] of ~left_wheel_joint and
~right_wheel_joint) and, with ~use_imu, imu (sensor_msgs/Imu: angular_velocity.z [rad/s]). Publishes odom
(nav_msgs/Odometry, frame ~odom_frame, child ~base_frame, twist in base_link, covariances) and, with
~publish_tf, the tf odom -> base_link. Parameters: project4.mapping.dead_reckoning.OdometryConfig.
Bad messages (NaN, a joint missing, time going backwards, an encoder jump) are dropped with a throttled
warning; with an old or missing IMU the heading comes from the wheels.
"""
import numpy as np
import rospy
import tf2_ros
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Imu, JointState

from project4.mapping.dead_reckoning import DeadReckoner, GyroIntegrator, OdometryConfig
from project4.ros.conversions import array_to_pose, array_to_transform, covariance_3x3_to_6x6
from project4.ros.interface import NodeInterface, Topic, Transform
from project4.ros.params import load_config_or_exit
from project4.ros.sim_clock import use_lean_clock

_WARNINGS = {
    'nan': 'non-finite wheel angle or stamp: message dropped',
    'time_backwards': 'wheel encoder time went backwards: restarting from this message',
    'jump': 'wheel angle jumped faster than max_wheel_speed (encoder reset or wrap): step dropped',
}


NOT_ESTIMATED = 1e6  # variance published for what the wheels do not measure (vy, z, roll, pitch)


INTERFACE = NodeInterface(
    executable='odometry',
    summary='Dead reckoning from the wheel encoders (and the gyro): an odometry source besides the scan matcher.',
    usage='rosrun project4 odometry',
    config=OdometryConfig,
    subscribes=(
        Topic('wheel_encoders', 'sensor_msgs/JointState', 'cumulative wheel angles [rad] of the two wheel joints'),
        Topic('imu', 'sensor_msgs/Imu', 'yaw rate (angular_velocity.z)', when='~use_imu'),
    ),
    publishes=(Topic('odom', 'nav_msgs/Odometry', 'pose, body twist and covariances, frame ~odom_frame'),),
    tf_broadcasts=(Transform('~odom_frame', '~base_frame', 'the dead-reckoned pose', when='~publish_tf'),),
)


def twist_covariance_6x6(cov2):
    """(v, w) covariance (2, 2) -> the 36 values of a ROS twist covariance (vx, ..., wz); others large."""
    cov3 = np.diag([0.0, NOT_ESTIMATED, 0.0])            # (vx, vy, wz): no lateral velocity measured
    cov3[np.ix_([0, 2], [0, 2])] = cov2
    return covariance_3x3_to_6x6(cov3, unobserved=NOT_ESTIMATED)


class OdometryNode:
    """Wires the topics to a DeadReckoner (and a GyroIntegrator when use_imu)."""

    def __init__(self, config):
        self.config = config
        self.reckoner = DeadReckoner(config)
        self.gyro = GyroIntegrator(config)
        self.odom_pub = rospy.Publisher('odom', Odometry, queue_size=10)
        self.tf_broadcaster = tf2_ros.TransformBroadcaster() if config.publish_tf else None
        self.encoder_sub = rospy.Subscriber('wheel_encoders', JointState, self.on_encoders, queue_size=50)
        self.imu_sub = rospy.Subscriber('imu', Imu, self.on_imu, queue_size=200) if config.use_imu else None

    def warn(self, text):
        rospy.logwarn_throttle_identical(self.config.warn_period, f"odometry: {text}")

    def on_imu(self, msg):
        status = self.gyro.add(msg.header.stamp.to_sec(), float(msg.angular_velocity.z), self.reckoner.stationary)
        if status:
            self.warn(f'IMU sample dropped ({status})')

    def on_encoders(self, msg):
        cfg = self.config
        try:
            i_l = msg.name.index(cfg.left_wheel_joint)
            i_r = msg.name.index(cfg.right_wheel_joint)
            left, right = float(msg.position[i_l]), float(msg.position[i_r])
        except (ValueError, IndexError):
            self.warn(f'JointState lacks {cfg.left_wheel_joint!r}/{cfg.right_wheel_joint!r} positions '
                      f'(names {list(msg.name)}, {len(msg.position)} positions): message dropped')
            return
        t = msg.header.stamp.to_sec()
        gyro_yaw = None
        if cfg.use_imu:
            if self.gyro.fresh(t):
                gyro_yaw = self.gyro.yaw_at(t)
            else:
                self.warn('no recent IMU sample: heading from the wheels')
        step = self.reckoner.update(t, left, right, gyro_yaw)
        if step.status in _WARNINGS:
            self.warn(_WARNINGS[step.status])
        if step.status not in ('', 'first'):
            return
        self.publish(msg.header.stamp, step)

    def publish(self, stamp, step):
        cfg = self.config
        odom = Odometry()
        odom.header.stamp = stamp
        odom.header.frame_id = cfg.odom_frame
        odom.child_frame_id = cfg.base_frame
        odom.pose.pose = array_to_pose(step.pose)
        cov = step.covariance + np.diag([1e-9, 1e-9, 1e-9])
        odom.pose.covariance = covariance_3x3_to_6x6(cov, unobserved=NOT_ESTIMATED)   # z, roll, pitch
        odom.twist.twist.linear.x = step.linear_velocity
        odom.twist.twist.angular.z = step.angular_velocity
        odom.twist.covariance = twist_covariance_6x6(self.reckoner.twist_covariance())
        self.odom_pub.publish(odom)
        if self.tf_broadcaster is not None:
            self.tf_broadcaster.sendTransform(array_to_transform(step.pose, cfg.odom_frame, cfg.base_frame, stamp))


def main():
    use_lean_clock()
    rospy.init_node('odometry')
    config = load_config_or_exit(OdometryConfig)
    OdometryNode(config)
    rospy.loginfo('odometry: wheel radius %.3f m, separation %.3f m, slip factor %.2f, use_imu %s',
                  config.wheel_radius, config.wheel_separation, config.slip_factor, config.use_imu)
    rospy.spin()
