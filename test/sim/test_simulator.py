"""Car kinematics, command handling, sensors, collisions and determinism of the simulator core."""
import math
import os

import numpy as np
import pytest

from project4.maps import OCCUPIED, OccupancyMap, load_map
from project4.sim.config import FRAME_FIELDS, SimulatorConfig
from project4.sim.simulator import (ClockSchedule, Collision, EncoderReading, GroundTruth, ImuReading, LidarReading,
                                    Simulator)
from project4.sim.vehicle import ackermann_angles
from project4.testing import seeded_rng
from data_paths import COURSE_MAP



def open_map(size_m=30.0, res=0.1):
    """A square room of size_m with 1-cell walls, centred on the origin."""
    n = int(round(size_m / res))
    data = np.zeros((n, n), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = OCCUPIED
    return OccupancyMap(data, res, (-size_m / 2, -size_m / 2, 0.0))


def make_sim(seed=0, occupancy_map=None, **overrides):
    cfg = dict(initial_pose_x=0.0, initial_pose_y=0.0, initial_pose_a=0.0)
    cfg.update(overrides)
    return Simulator(SimulatorConfig(**cfg), open_map() if occupancy_map is None else occupancy_map,
                     seeded_rng(seed))


def drive(sim, seconds, speed, steering, period=0.1):
    """Resend the command every `period` s (like a controller); returns the events."""
    events = []
    for _ in range(int(round(seconds / period))):
        sim.command(speed, steering)
        events += sim.advance(period)
    return events


def fit_circle(xy):
    a = np.c_[2 * xy[:, 0], 2 * xy[:, 1], np.ones(len(xy))]
    cx, cy, c = np.linalg.lstsq(a, (xy ** 2).sum(axis=1), rcond=None)[0]
    return math.sqrt(c + cx * cx + cy * cy)


@pytest.mark.parametrize('delta', [0.1, 0.2, -0.34])
def test_constant_steering_drives_the_bicycle_circle(delta):
    sim = make_sim()
    poses = []
    for _ in range(150):
        sim.command(0.5, delta)
        sim.advance(0.1)
        poses.append(sim.pose)
    poses = np.array(poses[20:])  # after the servo and speed ramps
    radius = fit_circle(poses[:, :2])
    assert radius == pytest.approx(0.325 / math.tan(abs(delta)), rel=0.03)
    turning = np.diff(np.unwrap(poses[:, 2]))
    assert np.all(np.sign(turning) == np.sign(delta))


def test_too_fast_cornering_slides_wider_than_the_bicycle_circle():
    sim = make_sim()
    for _ in range(40):
        sim.command(5.0, 0.34)
        sim.advance(0.05)
    vx, vy, wz = sim.car.base_velocity()
    assert abs(vy) > 0.2  # the rear axle slips sideways
    assert abs(wz - vx * math.tan(0.34) / 0.325) > 1.0  # far from the no-slip bicycle relation


def test_ackermann_inner_wheel_steers_more():
    left, right = ackermann_angles(0.3, 0.325, 0.2)
    assert left > 0.3 > right > 0
    assert math.tan(left) == pytest.approx(0.325 / (0.325 / math.tan(0.3) - 0.1))


def test_command_timeout_stops_the_car():
    sim = make_sim()
    drive(sim, 2.0, 2.0, 0.0)
    assert sim.car.base_velocity()[0] == pytest.approx(2.0, abs=0.05)
    sim.advance(0.4)  # younger than the 0.5 s timeout: still driving
    assert sim.car.base_velocity()[0] == pytest.approx(2.0, abs=0.05)
    sim.advance(1.5)
    x_stopped = sim.pose[0]
    assert abs(sim.car.base_velocity()[0]) < 1e-6
    sim.advance(1.0)
    assert sim.pose[0] == pytest.approx(x_stopped, abs=1e-6)


def test_a_stop_in_a_curve_keeps_the_rear_on_the_road():
    # all four wheels brake: stopping at max_decel (6 m/s^2) from 3 m/s in a curve stays on the bicycle arc
    # (rear-wheel braking alone spent the rear grip on it and the car turned 147 deg, sliding 71 deg)
    sim = make_sim()
    drive(sim, 4.0, 3.0, 0.15, period=0.05)
    start_yaw, slip = sim.pose[2], 0.0
    for _ in range(40):                                   # no more commands: the timeout stop
        sim.advance(0.05)
        vx, vy, _ = sim.car.base_velocity()
        if abs(vx) > 0.05:
            slip = max(slip, abs(math.degrees(math.atan2(vy, vx))))
    assert slip < 3.0
    turned = abs(math.degrees(np.unwrap([start_yaw, sim.pose[2]])[1] - start_yaw))
    # the arc of 0.5 s at 3 m/s, then 0.75 m of braking, on radius 0.325 / tan(0.15) = 2.15 m: 60 deg
    assert turned == pytest.approx(60.0, abs=8.0)


def test_bad_commands_are_clamped_or_dropped():
    sim = make_sim()
    result = sim.command(100.0, 2.0)
    assert result.accepted and 'speed' in result.warning and 'steering_angle' in result.warning
    for _ in range(20):
        sim.command(100.0, 0.0)
        sim.advance(0.1)
    assert sim.car.base_velocity()[0] == pytest.approx(5.0, abs=0.01)
    result = sim.command(float('nan'), 0.0)
    assert not result.accepted and 'non-finite' in result.warning
    assert not sim.command('fast', 0.0).accepted
    sim.advance(0.2)  # the last good command still holds
    assert sim.car.base_velocity()[0] == pytest.approx(5.0, abs=0.01)
    sim.command(-9.0, -5.0)
    sim.advance(0.05)
    assert sim.car.steering == pytest.approx(-3.0 * 0.05, abs=1e-9)  # servo rate limit
    for _ in range(30):
        sim.command(-9.0, -5.0)
        sim.advance(0.2)
    assert sim.car.steering == pytest.approx(-0.34)
    assert sim.car.base_velocity()[0] == pytest.approx(-1.0, abs=0.02)
    assert sim.command(1.0, 0.0).warning == ''


def test_acceleration_is_limited():
    sim = make_sim()
    sim.command(5.0, 0.0)
    sim.advance(0.5)
    assert sim.car.base_velocity()[0] == pytest.approx(4.0 * 0.5, abs=0.05)


def test_sensor_rates_and_shapes():
    sim = make_sim()
    events = drive(sim, 1.0, 1.0, 0.1)
    kinds = {k: [e for e in events if isinstance(e, k)] for k in (LidarReading, EncoderReading, ImuReading, GroundTruth)}
    assert [len(kinds[k]) for k in (LidarReading, EncoderReading, ImuReading, GroundTruth)] == [40, 50, 100, 50]
    stamps = [e.stamp for e in kinds[LidarReading]]
    np.testing.assert_allclose(np.diff(stamps), 0.025, atol=1e-9)
    assert kinds[LidarReading][0].ranges.shape == (1081,)
    assert kinds[EncoderReading][0].position.shape == (2,)


def test_encoders_count_ticks_of_the_distance_driven():
    sim = make_sim(encoder_slip_std=0.0, encoder_velocity_noise_std=0.0)
    events = drive(sim, 3.0, 1.0, 0.0)
    enc = [e for e in events if isinstance(e, EncoderReading)][-1]
    quantum = 2 * math.pi / 1024
    ticks = enc.position / quantum
    np.testing.assert_allclose(ticks, np.round(ticks), atol=1e-6)
    distance = sim.pose[0]  # straight along +x from 0
    np.testing.assert_allclose(enc.position * 0.05, distance, atol=quantum * 0.05 + 1e-9)
    np.testing.assert_allclose(enc.velocity, 1.0 / 0.05, atol=0.05)
    # turning left: the right wheel runs faster
    events = drive(sim, 2.0, 1.0, 0.3)
    enc = [e for e in events if isinstance(e, EncoderReading)][-1]
    assert enc.velocity[1] > enc.velocity[0]


def test_imu_bias_and_noise_statistics_at_rest():
    sim = make_sim(seed=11, imu_gyro_noise_std=0.01, imu_gyro_bias=0.003, imu_accel_noise_std=0.1,
                   imu_accel_bias_x=0.05, imu_accel_bias_y=-0.04)
    imu = [e for e in sim.advance(20.0) if isinstance(e, ImuReading)]
    gyro = np.array([e.angular_velocity_z for e in imu])
    acc = np.array([e.linear_acceleration for e in imu[1:]])
    assert len(gyro) == 2000
    assert gyro.mean() == pytest.approx(0.003, abs=0.001)
    assert gyro.std() == pytest.approx(0.01, rel=0.05)
    assert acc[:, 0].mean() == pytest.approx(0.05, abs=0.01)
    assert acc[:, 1].mean() == pytest.approx(-0.04, abs=0.01)
    assert acc[:, 0].std() == pytest.approx(0.1, rel=0.05)
    assert np.all(acc[:, 2] == 9.81)


def test_imu_measures_centripetal_acceleration():
    sim = make_sim(imu_gyro_noise_std=0.0, imu_gyro_bias=0.0, imu_accel_noise_std=0.0, imu_accel_bias_x=0.0,
                   imu_accel_bias_y=0.0)
    events = drive(sim, 10.0, 1.0, 0.2)
    imu = [e for e in events if isinstance(e, ImuReading)][-100:]
    radius = 0.325 / math.tan(0.2)
    assert np.mean([e.angular_velocity_z for e in imu]) == pytest.approx(1.0 / radius, rel=0.02)
    assert np.mean([e.linear_acceleration[1] for e in imu]) == pytest.approx(1.0 / radius, rel=0.03)


def test_pose_is_free_sees_a_single_wall_cell_under_the_car():
    grid = open_map(size_m=10.0, res=0.05)
    data = grid.data.copy()
    data[100, 101] = OCCUPIED              # the cell [0.05, 0.1] x [0, 0.05], under the car's front half
    sim = make_sim(occupancy_map=OccupancyMap(data, grid.resolution, grid.origin))
    assert not sim.pose_is_free(np.array([0.0, 0.01, 0.0]))
    assert sim.pose_is_free(np.array([0.0, 1.0, 0.0]))


def test_driving_into_a_wall_is_one_collision_and_reset_teleport():
    sim = make_sim(initial_pose_x=12.0)
    events = drive(sim, 4.0, 1.0, 0.0)  # the wall's face is at x = 14.9, 2.9 m ahead of base_link
    collisions = [e for e in events if isinstance(e, Collision)]
    assert len(collisions) == 1 and sim.collisions == 1
    assert collisions[0].position[0] == pytest.approx(14.9 - 0.4125, abs=0.05)
    assert sim.pose[0] < 14.9 - 0.4
    # the lidar sees the wall the body touches: front bumper 0.4125 m, laser 0.265 m ahead of base_link
    ahead = sim.lidar.ideal_scan(sim.laser_pose())[540]
    assert ahead == pytest.approx(0.4125 - 0.265, abs=0.01)
    sim.reset()
    assert np.allclose(sim.pose, [12.0, 0.0, 0.0]) and sim.car.base_velocity() == (0.0, 0.0, 0.0)
    assert not sim.teleport((14.95, 0.0, 0.0))  # into the wall: refused
    assert sim.teleport((-3.0, 2.0, 1.0))
    sim.advance(1.0)
    np.testing.assert_allclose(sim.pose, [-3.0, 2.0, 1.0], atol=1e-9)  # at rest, no command
    assert not sim.teleport((float('nan'), 0.0, 0.0))


def test_seed_makes_runs_identical():
    m = load_map(COURSE_MAP)

    def run(seed):
        sim = make_sim(seed, m, initial_pose_x=-3.5, initial_pose_y=12.0)
        events = drive(sim, 2.0, 2.0, -0.15)
        return np.concatenate([e.ranges for e in events if isinstance(e, LidarReading)]), sim.pose

    (a, pa), (b, pb), (c, _) = run(3), run(3), run(4)
    assert np.array_equal(a, b) and np.array_equal(pa, pb)
    assert not np.array_equal(a, c)


def test_validate_rejects_bad_parameters():
    with pytest.raises(ValueError, match='physics_rate'):
        SimulatorConfig(physics_rate=100.0).validate()
    with pytest.raises(ValueError, match='imu_rate'):
        SimulatorConfig(imu_rate=500.0).validate()
    with pytest.raises(ValueError, match='max_steering_angle'):
        SimulatorConfig(max_steering_angle=2.0).validate()
    with pytest.raises(ValueError, match='wheelbase'):
        SimulatorConfig(wheelbase=float('nan')).validate()
    with pytest.raises(ValueError, match='clock_rate'):
        SimulatorConfig(clock_rate=400.0).validate()
    with pytest.raises(ValueError, match='clock_rate'):
        SimulatorConfig(clock_rate=0.0).validate()
    with pytest.raises(ValueError, match='publish_queue_size'):
        SimulatorConfig(publish_queue_size=-1).validate()
    with pytest.raises(ValueError, match='sync_lead'):
        SimulatorConfig(sync_lead=-0.1).validate()


@pytest.mark.parametrize('value', ['', '/base_link', 'car 1/base_link', ' base_link'])
def test_validate_rejects_a_frame_that_is_no_tf_name(value):
    with pytest.raises(ValueError, match='base_frame'):
        SimulatorConfig(base_frame=value).validate()


def test_validate_rejects_two_frames_of_one_name_and_takes_prefixed_ones():
    with pytest.raises(ValueError, match='different frames'):
        SimulatorConfig(laser_frame='base_link').validate()
    prefixed = SimulatorConfig(**{name: f'car2/{getattr(SimulatorConfig(), name)}' for name in FRAME_FIELDS})
    assert prefixed.validate().base_frame == 'car2/base_link'


@pytest.mark.parametrize('clock_rate', [100.0, 120.0, 200.0, 33.0])
def test_clock_schedule_rate_and_no_message_ahead_of_the_clock(clock_rate):
    sim = make_sim()
    clock = ClockSchedule(clock_rate, sim.config.physics_rate)
    ticks, quiet_ticks, last_clock = [], 0, 0.0
    for _ in range(int(sim.config.physics_rate)):  # 1 s
        events = sim.step()
        if clock.due(sim.step_count, bool(events)):
            last_clock = sim.time
            ticks.append(sim.time)
            quiet_ticks += not events
        for e in events:  # every message is stamped at or before the last clock
            assert e.stamp <= last_clock + 1e-12
    # at least clock_rate ticks a second, at most clock_rate plus the message steps
    message_steps = len(ticks) - quiet_ticks
    assert len(ticks) >= int(clock_rate)
    assert len(ticks) <= int(clock_rate) + message_steps
    gap = math.ceil(sim.config.physics_rate / clock_rate) / sim.config.physics_rate  # whole physics steps
    assert np.diff(np.concatenate([[0.0], ticks])).max() <= gap + 1e-9


def test_clock_schedule_alone_is_exactly_the_rate():
    clock = ClockSchedule(100.0, 200.0)
    steps = [k for k in range(1, 201) if clock.due(k)]
    assert steps == list(range(2, 201, 2))
    with pytest.raises(ValueError, match='clock_rate'):
        ClockSchedule(300.0, 200.0)
