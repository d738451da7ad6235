"""The simulator's stepping core, without ROS: Box2D world + racecar + lidar, encoders, IMU.

    sim = Simulator(SimulatorConfig(), load_map('maps/mymap.yaml'), np.random.default_rng(0))
    sim.command(speed=1.0, steering_angle=0.1)      # like one AckermannDriveStamped message
    for event in sim.advance(1.0):                   # 1 s of simulated time
        ...                                          # LidarReading, EncoderReading, ImuReading, GroundTruth, Collision
    # with a depth camera (project4.sim.depth_camera): CameraReading events at its rate as well
    sim = Simulator(config, grid, rng, camera_config=DepthCameraConfig(), floor_texture=texture)

Time is `step_count / physics_rate` [s] from 0. A sensor of rate f fires on the physics steps where
floor(step * f / physics_rate) increases, so it runs at exactly f on average (40 Hz lidar = every 5th
step at 200 Hz) and its readings carry that step's time. The scan is taken at one instant (no motion
distortion). A command older than `cmd_timeout` (sim time of its arrival) makes the car brake to a stop.
Collisions are Box2D contacts between the car and a wall; one collision is a change from touching
nothing to touching something.
"""
import math
from typing import NamedTuple

import Box2D
import numpy as np

from project4.sim.config import SimulatorConfig
from project4.sim.depth_camera import CameraFrame, DepthCamera, DepthCameraConfig, default_floor_texture
from project4.sim.lidar import Lidar, LidarModel, RayCaster
from project4.sim.sensors import Imu, WheelEncoders
from project4.sim.vehicle import Car
from project4.sim.walls import WallGeometry


class LidarReading(NamedTuple):
    """A lidar scan: stamp [s], ranges (num_beams,) float32 [m] (+inf = no return), laser pose (3,) world."""
    stamp: float
    ranges: np.ndarray
    laser_pose: np.ndarray


class EncoderReading(NamedTuple):
    """Rear wheel encoders: stamp [s], position (2,) [rad] quantized, velocity (2,) [rad/s]; left, right."""
    stamp: float
    position: np.ndarray
    velocity: np.ndarray


class ImuReading(NamedTuple):
    """IMU: stamp [s], angular_velocity_z [rad/s], linear_acceleration (3,) [m/s^2] body frame."""
    stamp: float
    angular_velocity_z: float
    linear_acceleration: np.ndarray


class GroundTruth(NamedTuple):
    """True state: stamp [s], base_link pose (3,) world, twist (vx, vy [m/s] body frame, wz [rad/s])."""
    stamp: float
    pose: np.ndarray
    twist: tuple


class Collision(NamedTuple):
    """The car started touching a wall: stamp [s], running count, base_link position (2,) world [m]."""
    stamp: float
    count: int
    position: np.ndarray


class CameraReading(NamedTuple):
    """A depth camera frame: stamp [s] and the rendered `CameraFrame` (depth, rgb, labels, base pose)."""
    stamp: float
    frame: CameraFrame


class CommandResult(NamedTuple):
    """What `Simulator.command` did: accepted (bool) and a warning text ('' when the command was fine)."""
    accepted: bool
    warning: str


class _ContactCounter(Box2D.b2ContactListener):
    """Counts car-wall contacts and how often the car went from touching nothing to touching a wall."""

    def __init__(self, car_body):
        super().__init__()
        self.car_body = car_body
        self.touching = 0
        self.started = 0  # contact onsets not yet reported

    def BeginContact(self, contact):  # noqa: N802 (Box2D's name)
        if self.car_body in (contact.fixtureA.body, contact.fixtureB.body):
            self.touching += 1
            if self.touching == 1:
                self.started += 1

    def EndContact(self, contact):  # noqa: N802
        if self.car_body in (contact.fixtureA.body, contact.fixtureB.body):
            self.touching = max(self.touching - 1, 0)


def _first_step(n, rate, physics_rate):
    """The physics step of a rate-`rate` sensor's n-th reading: the first k with floor(k rate / pr) >= n."""
    return math.ceil(n * physics_rate / rate - 1e-9)


class ClockSchedule:
    """The physics steps on which the simulator publishes its clock (/clock in the node).

    A step is a clock step when floor(step * clock_rate / physics_rate) increases (clock_rate on average, the
    same rule as the sensors) or when the step publishes a message: then no message is ever stamped later than
    the last clock, while quiet steps (most of them at 200 Hz physics) cost nothing."""

    def __init__(self, clock_rate, physics_rate):
        if not (math.isfinite(clock_rate) and 0 < clock_rate <= physics_rate):
            raise ValueError(f'clock_rate must lie in (0, physics_rate = {physics_rate!r}] Hz, got {clock_rate!r}')
        self.clock_rate, self.physics_rate = float(clock_rate), float(physics_rate)
        self._n = 1
        self._next = _first_step(1, clock_rate, physics_rate)

    def due(self, step, publishing=False):
        """Whether physics step `step` (1, 2, ... in increasing order) publishes the clock; publishing: the
        step publishes some message."""
        tick = step >= self._next
        if tick:
            self._n = int(math.floor(step * self.clock_rate / self.physics_rate + 1e-9)) + 1
            self._next = _first_step(self._n, self.clock_rate, self.physics_rate)
        return tick or publishing


class Simulator:
    """The racecar world. Not thread-safe: the caller serialises `command`, `advance`, `reset`, `teleport`."""

    def __init__(self, config: SimulatorConfig, occupancy_map, rng: np.random.Generator,
                 camera_config: DepthCameraConfig = None, floor_texture=None):
        """camera_config: a depth camera rendering at its rate (None: no camera); floor_texture: its
        FloorTexture (None: `default_floor_texture` of the map)."""
        self.config = config.validate()
        c = config
        self.rng = rng
        self.walls = WallGeometry.from_map(occupancy_map)
        self.caster = RayCaster.from_walls(self.walls)
        self.lidar = Lidar(self.caster, LidarModel(c.num_beams, c.angle_min, c.angle_max, c.range_min,
                                                   c.range_max, c.range_noise_std, c.dropout_probability))
        self.world = Box2D.b2World(gravity=(0.0, 0.0), doSleep=False)
        self.wall_body = self.world.CreateStaticBody(position=(0.0, 0.0))
        for cx, cy, hx, hy, angle in np.concatenate([self.walls.world_rectangles(),
                                                     self.walls.border_rectangles()]):
            self.wall_body.CreatePolygonFixture(box=(hx, hy, (cx, cy), angle), friction=0.3)
        self.start_pose = np.array([c.initial_pose_x, c.initial_pose_y, c.initial_pose_a], dtype=float)
        self.car = Car(self.world, c, self.start_pose)
        self.contacts = _ContactCounter(self.car.body)
        self.world.contactListener = self.contacts
        # one generator per noise source, all derived from `rng`, so each sensor's noise is reproducible
        self.lidar_rng, encoder_rng, imu_rng = (np.random.default_rng(s) for s in rng.integers(0, 2 ** 63, 3))
        self.encoders = WheelEncoders(c.track, c.wheel_radius, c.encoder_ticks_per_rev, c.encoder_slip_std,
                                      c.encoder_velocity_noise_std, encoder_rng)
        self.imu = Imu(c.imu_gyro_noise_std, c.imu_gyro_bias, c.imu_accel_noise_std,
                       (c.imu_accel_bias_x, c.imu_accel_bias_y), c.gravity, imu_rng)
        self.camera = None
        if camera_config is not None:
            if camera_config.rate > c.physics_rate:
                raise ValueError(f'camera parameter rate ({camera_config.rate!r} Hz) must not exceed physics_rate '
                                 f'({c.physics_rate!r} Hz)')
            texture = floor_texture if floor_texture is not None else default_floor_texture(occupancy_map)
            self.camera = DepthCamera(camera_config, self.caster, texture)
            self.camera_rng = np.random.default_rng(rng.integers(0, 2 ** 63))  # drawn after the others: they
            #                                                                   stay as without a camera
        self.dt = 1.0 / c.physics_rate
        self.step_count = 0
        self.collisions = 0
        self._cmd = (0.0, 0.0, 0.0, 0.0)  # speed, steering, accel, steering rate
        self._cmd_time = -math.inf
        self._laser_offset = np.array([c.laser_x, c.laser_y, 0.0])
        # [kind, rate, readings so far, step of the next reading]
        self._schedule = [[kind, rate, 1, _first_step(1, rate, c.physics_rate)] for kind, rate in (
            ('scan', c.scan_rate), ('encoders', c.encoder_rate), ('imu', c.imu_rate),
            ('ground_truth', c.ground_truth_rate))]
        if self.camera is not None:
            rate = self.camera.config.rate
            self._schedule.append(['camera', rate, 1, _first_step(1, rate, c.physics_rate)])

    @property
    def time(self):
        """Simulated time [s]."""
        return self.step_count * self.dt

    @property
    def pose(self):
        """(3,) true base_link pose in the map frame."""
        return self.car.pose

    def laser_pose(self, pose=None):
        """(3,) world pose of the laser for base_link pose `pose` (default: the car's)."""
        x, y, yaw = self.car.pose if pose is None else pose
        c, s = math.cos(yaw), math.sin(yaw)
        ox, oy = self._laser_offset[:2]
        return np.array([x + c * ox - s * oy, y + s * ox + c * oy, yaw])

    def command(self, speed, steering_angle, acceleration=0.0, steering_angle_velocity=0.0):
        """Set the drive command (AckermannDrive fields: m/s, rad, m/s^2, rad/s), received now.

        Non-finite values drop the command; values beyond the limits are clamped. Either way the
        result's `warning` says so.
        """
        c = self.config
        values = (speed, steering_angle, acceleration, steering_angle_velocity)
        try:
            values = tuple(float(v) for v in values)
        except (TypeError, ValueError):
            return CommandResult(False, f'drive command dropped: values must be numbers, got {values!r}')
        if not all(math.isfinite(v) for v in values):
            return CommandResult(False, f'drive command dropped: non-finite value in speed={values[0]}, '
                                        f'steering_angle={values[1]}, acceleration={values[2]}, '
                                        f'steering_angle_velocity={values[3]}')
        speed, steer, accel, steer_rate = values
        warning = []
        if not c.min_speed <= speed <= c.max_speed:
            warning.append(f'speed {speed:.3f} clamped to [{c.min_speed}, {c.max_speed}] m/s')
            speed = min(max(speed, c.min_speed), c.max_speed)
        if abs(steer) > c.max_steering_angle:
            warning.append(f'steering_angle {steer:.3f} clamped to +-{c.max_steering_angle} rad')
            steer = math.copysign(c.max_steering_angle, steer)
        self._cmd = (speed, steer, abs(accel), abs(steer_rate))
        self._cmd_time = self.time
        return CommandResult(True, ('drive command: ' + '; '.join(warning)) if warning else '')

    def reset(self):
        """Back to the start pose at rest, command cleared (collision count kept)."""
        self.teleport(self.start_pose, check=False)

    def teleport(self, pose, check=True):
        """Move the car to map pose (x, y, yaw) at rest and clear the command; False (and no move) if the
        pose is not finite or (with `check`) the car's footprint there overlaps a wall."""
        pose = np.asarray(pose, dtype=float).reshape(3)
        if not np.all(np.isfinite(pose)):
            return False
        if check and not self.pose_is_free(pose):
            return False
        self.car.set_pose(pose)
        self._cmd = (0.0, 0.0, 0.0, 0.0)
        self._cmd_time = -math.inf
        self.imu.reset()
        return True

    def pose_is_free(self, pose):
        """Whether the car's box at base_link pose (x, y, yaw) lies in free cells (sampled at half a cell)."""
        corners = self.car.footprint()
        x0, x1 = corners[0, 0], corners[1, 0]
        h = corners[2, 1]
        step = 0.5 * self.walls.occupancy_map.resolution
        gx, gy = np.meshgrid(np.linspace(x0, x1, int(np.ceil((x1 - x0) / step)) + 1),
                             np.linspace(-h, h, int(np.ceil(2 * h / step)) + 1))
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        px, py = x + c * gx - s * gy, y + s * gx + c * gy
        return not bool(np.any(self.walls.is_wall(px.ravel(), py.ravel())))

    def step(self):
        """One physics step; returns the list of events it produced (usually empty)."""
        c = self.config
        speed, steer, accel, steer_rate = self._cmd
        if self.time - self._cmd_time > c.cmd_timeout:
            speed = 0.0
        self.car.control(speed, steer, self.dt, accel, steer_rate)
        self.world.Step(self.dt, 8, 3)
        k = self.step_count = self.step_count + 1
        t = k * self.dt
        vx, vy, wz = self.car.base_velocity()
        self.encoders.update(vx, wz, self.dt)
        events = []
        if self.contacts.started:
            self.collisions += self.contacts.started
            self.contacts.started = 0
            events.append(Collision(t, self.collisions, self.car.pose[:2]))
        for entry in self._schedule:
            if k < entry[3]:
                continue
            kind = entry[0]
            entry[2] += 1
            entry[3] = _first_step(entry[2], entry[1], c.physics_rate)
            if kind == 'scan':
                laser = self.laser_pose()
                events.append(LidarReading(t, self.lidar.scan(laser, self.lidar_rng), laser))
            elif kind == 'encoders':
                events.append(EncoderReading(t, *self.encoders.read()))
            elif kind == 'camera':
                events.append(CameraReading(t, self.camera.render(self.car.pose, self.camera_rng)))
            elif kind == 'imu':
                yaw = self.car.body.angle
                cy, sy = math.cos(yaw), math.sin(yaw)
                gyro, acc = self.imu.read(t, yaw, (cy * vx - sy * vy, sy * vx + cy * vy), wz)
                events.append(ImuReading(t, gyro, acc))
            else:
                events.append(GroundTruth(t, self.car.pose, (vx, vy, wz)))
        return events

    def advance(self, duration):
        """Step for `duration` [s] of simulated time (whole physics steps); returns all events in order."""
        events = []
        for _ in range(max(int(round(duration / self.dt)), 0)):
            events.extend(self.step())
        return events
