"""Every parameter of the simulator, with its default (the node's private parameters carry these names)."""
import math
from dataclasses import dataclass, fields

FRAME_FIELDS = ('map_frame', 'odom_frame', 'base_frame', 'laser_frame', 'camera_frame', 'optical_frame')


@dataclass(frozen=True)
class SimulatorConfig:
    """The racecar simulator's parameters (MIT racecar / course Project 4 values by default).

    Topics are named by the node (relative names: a launch file's `<group ns>` moves them); frames and
    everything else live here. base_link is the rear axle centre (REP 105 racecar convention), x forward,
    y left.
    """

    # World and start
    map_file: str = ''                   # map_server YAML the walls are built from
    initial_pose_x: float = -3.5         # [m] start pose in the map frame (course start)
    initial_pose_y: float = 12.0         # [m] start pose y
    initial_pose_a: float = 0.0          # [rad] start pose yaw
    physics_rate: float = 200.0          # [Hz] Box2D steps per simulated second (>= 200)
    real_time_factor: float = 1.0        # simulated / wall time; 0 = as fast as possible
    clock_rate: float = 100.0            # [Hz] of sim time: /clock at least this often, and on every step that
    #                                      publishes a message (so no stamp is ahead of the clock)
    publish_queue_size: int = 0          # rospy queue of the high-rate topics; 0 = synchronous publishing (fastest)
    sync_topic: str = ''                 # lockstep: a topic of stamped messages (Header first, any type) that the
    #                                      slowest consumer publishes per input it processed, e.g. odom of the
    #                                      scan matcher, or several separated by spaces (the clock waits for the
    #                                      slowest: 'odom /car2/odom' for two stacks on one clock); '' = off
    sync_lead: float = 0.1               # [s] sim time the simulator may run ahead of the newest sync_topic stamp
    sync_timeout: float = 1.0            # [s] wall: a consumer silent this long is not waited for (warning)
    publish_clock: bool = True           # publish /clock, paced by real_time_factor; false: follow the /clock
    #                                      another simulator publishes (a second stack on the same master), each
    #                                      physics step once /clock has reached its time
    random_seed: int = -1                # -1 = seed from entropy
    publish_odom_tf: bool = False        # publish ideal odom -> base_link (odom frame == map frame)
    ground_truth_rate: float = 50.0      # [Hz] /ground_truth/odom (and odom tf)
    path_publish_rate: float = 2.0       # [Hz] /ground_truth/path
    publish_camera: bool = False         # the depth camera (project4.sim.depth_camera; its parameters are
    #                                      ~camera/<name>, DepthCameraConfig)
    # Frames (a second stack on the same master prefixes them, e.g. car2/base_link)
    map_frame: str = 'map'               # the world frame: ground truth, ~teleport poses
    odom_frame: str = 'odom'             # parent of the ideal odometry tf (publish_odom_tf)
    base_frame: str = 'base_link'        # the car: imu, footprint, parent of the sensor mounts
    laser_frame: str = 'laser'           # the lidar: frame of the scans
    camera_frame: str = 'camera_link'    # the depth camera's mount (x forward, z up)
    optical_frame: str = 'camera_optical'  # the depth camera's optical frame: its images and camera_info
    # Car body and wheels
    wheelbase: float = 0.325             # [m] rear to front axle
    track: float = 0.2                   # [m] left to right wheel centres
    wheel_radius: float = 0.05           # [m] wheel radius
    body_length: float = 0.5             # [m] collision box
    body_width: float = 0.3              # [m] collision box width
    body_rear_overhang: float = 0.0875   # [m] box's rear edge behind the rear axle
    mass: float = 3.5                    # [kg] car mass
    front_weight_fraction: float = 0.45  # share of the weight on the front axle
    tire_friction: float = 0.9           # Coulomb friction coefficient tire/floor (caps lateral grip)
    # Actuator limits (commands beyond them are clamped)
    max_steering_angle: float = 0.34     # [rad] |bicycle steering angle|
    max_steering_rate: float = 3.0       # [rad/s] servo slew rate
    max_speed: float = 5.0               # [m/s] forward
    min_speed: float = -1.0              # [m/s] (negative: reverse allowed down to this)
    max_accel: float = 4.0               # [m/s^2] speeding up
    max_decel: float = 6.0               # [m/s^2] braking
    cmd_timeout: float = 0.5             # [s] sim time: an older command means stop
    # Lidar (Hokuyo), mounted at (laser_x, laser_y, laser_z) in base_link
    laser_x: float = 0.265               # [m] lidar position ahead of the rear axle
    laser_y: float = 0.0                 # [m] lidar position to the left
    laser_z: float = 0.075               # [m] lidar height (static tf only)
    scan_rate: float = 40.0              # [Hz] scans per second
    num_beams: int = 1081               # beams per scan
    angle_min: float = -2.356194         # [rad] bearing of the first beam
    angle_max: float = 2.356194          # [rad] bearing of the last beam
    range_min: float = 0.1               # [m] shorter returns read as no return
    range_max: float = 10.0              # [m] farthest return
    range_noise_std: float = 0.01        # [m] Gaussian noise per return
    dropout_probability: float = 0.001   # chance a beam returns nothing (reads +inf)
    # Rear wheel encoders
    encoder_rate: float = 50.0           # [Hz] /wheel_encoders messages per second
    encoder_ticks_per_rev: int = 1024    # position quantum = 2 pi / ticks [rad]
    encoder_slip_std: float = 0.01       # relative std of each step's wheel rotation vs ground travel
    encoder_velocity_noise_std: float = 0.05  # [rad/s] on the reported wheel rates
    # IMU at base_link
    imu_rate: float = 100.0              # [Hz] /imu messages per second
    imu_gyro_noise_std: float = 0.005    # [rad/s] Gaussian noise of the yaw rate
    imu_gyro_bias: float = 0.002         # [rad/s] constant
    imu_accel_noise_std: float = 0.05    # [m/s^2] Gaussian noise of the accelerations
    imu_accel_bias_x: float = 0.02       # [m/s^2] constant
    imu_accel_bias_y: float = -0.02      # [m/s^2] constant
    gravity: float = 9.81                # [m/s^2] (linear_acceleration.z)

    def validate(self):
        """Raise ValueError naming the first parameter with an impossible value."""
        positive = ('physics_rate', 'clock_rate', 'ground_truth_rate', 'path_publish_rate', 'wheelbase', 'track',
                    'wheel_radius', 'body_length', 'body_width', 'mass', 'max_steering_rate', 'max_accel',
                    'max_decel', 'cmd_timeout', 'scan_rate', 'range_max', 'encoder_rate', 'imu_rate',
                    'encoder_ticks_per_rev', 'gravity', 'tire_friction', 'max_speed')
        non_negative = ('real_time_factor', 'sync_lead', 'sync_timeout', 'range_min', 'range_noise_std',
                        'encoder_slip_std', 'encoder_velocity_noise_std', 'imu_gyro_noise_std', 'imu_accel_noise_std',
                        'body_rear_overhang', 'max_steering_angle')
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f'simulator parameter {f.name} must be finite, got {value!r}')
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f'simulator parameter {name} must be positive, got {getattr(self, name)!r}')
        for name in non_negative:
            if not getattr(self, name) >= 0:
                raise ValueError(f'simulator parameter {name} must be >= 0, got {getattr(self, name)!r}')
        if self.sync_topic and not self.sync_lead > 1.0 / self.scan_rate:
            raise ValueError(f'simulator parameter sync_lead must exceed one scan period (1/scan_rate = '
                             f'{1.0 / self.scan_rate:.3f} s) when sync_topic is set, got {self.sync_lead!r}')
        for name in FRAME_FIELDS:
            value = getattr(self, name)
            if not value or value != value.strip() or ' ' in value or value.startswith('/'):
                raise ValueError(f'simulator parameter {name} must be a tf frame name (not empty, no spaces, no '
                                 f'leading /), got {value!r}')
        frames = [getattr(self, name) for name in FRAME_FIELDS]
        if len(set(frames)) != len(frames):
            raise ValueError(f'simulator parameters {", ".join(FRAME_FIELDS)} must be different frames, got '
                             f'{frames!r}')
        if self.physics_rate < 200:
            raise ValueError(f'simulator parameter physics_rate must be >= 200 Hz, got {self.physics_rate!r}')
        for name in ('scan_rate', 'encoder_rate', 'imu_rate', 'ground_truth_rate', 'clock_rate'):
            if getattr(self, name) > self.physics_rate:
                raise ValueError(f'simulator parameter {name} ({getattr(self, name)!r} Hz) must not exceed '
                                 f'physics_rate ({self.physics_rate!r} Hz)')
        if not 0 < self.front_weight_fraction < 1:
            raise ValueError(f'simulator parameter front_weight_fraction must lie in (0, 1), '
                             f'got {self.front_weight_fraction!r}')
        if not 0 <= self.dropout_probability <= 1:
            raise ValueError(f'simulator parameter dropout_probability must lie in [0, 1], '
                             f'got {self.dropout_probability!r}')
        if not self.max_steering_angle < math.pi / 2:
            raise ValueError(f'simulator parameter max_steering_angle must be below pi/2, '
                             f'got {self.max_steering_angle!r}')
        if self.min_speed > 0:
            raise ValueError(f'simulator parameter min_speed must be <= 0, got {self.min_speed!r}')
        if self.publish_queue_size < 0:
            raise ValueError(f'simulator parameter publish_queue_size must be >= 0, got {self.publish_queue_size!r}')
        if self.num_beams < 1:
            raise ValueError(f'simulator parameter num_beams must be >= 1, got {self.num_beams!r}')
        if not self.angle_min < self.angle_max:
            raise ValueError(f'simulator parameter angle_max ({self.angle_max!r}) must exceed angle_min '
                             f'({self.angle_min!r})')
        if not self.range_min < self.range_max:
            raise ValueError(f'simulator parameter range_max ({self.range_max!r}) must exceed range_min '
                             f'({self.range_min!r})')
        if self.body_rear_overhang >= self.body_length:
            raise ValueError(f'simulator parameter body_rear_overhang must be below body_length, '
                             f'got {self.body_rear_overhang!r}')
        return self
