"""LapMission closed loop on the simulator core (ground-truth pose, offline), the extrapolator, errors."""
import dataclasses
import os

import numpy as np
import pytest

from project4.control.mission import LapMission, MainConfig, PoseExtrapolator, State
from project4.geometry import compose
from project4.maps import load_map
from project4.planning.map_rotation import RotatedMap
from project4.testing import seeded_rng
from data_paths import COURSE_MAP, ROOM_MAP, needs



def drive(yaml_path, config, max_time=60.0, seed=0):
    """Run the mission on the Box2D simulator with its true pose at 60 Hz of the simulator's clock (as ROS time
    in the node); returns (mission, sim, poses)."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    grid = load_map(yaml_path)
    mission = LapMission(config, seeded_rng(seed))
    assert mission.plan(RotatedMap.from_occupancy(grid)), mission.error
    sim_cfg = dataclasses.replace(SimulatorConfig(), initial_pose_x=config.start_x, initial_pose_y=config.start_y,
                                  initial_pose_a=config.start_yaw, num_beams=9)
    sim = Simulator(sim_cfg, grid, seeded_rng(seed))
    poses = []
    for k in range(int(max_time * config.rate)):
        cmd = mission.tick(sim.time, sim.pose)
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        sim.advance((k + 1) / config.rate - sim.time)     # whole physics steps, 60 Hz on average
        poses.append(sim.pose)
        if mission.state == State.FINISH:
            break
    return mission, sim, np.array(poses)


def test_one_lap_on_the_course_map():
    config = MainConfig(laps=1)
    mission, sim, poses = drive(COURSE_MAP, config)
    assert mission.state == State.FINISH and not mission.error
    assert mission.laps_completed() == 1
    assert sim.collisions == 0
    lap = mission.lap_times[0]
    assert 10.0 < lap < 30.0
    assert mission.distance / lap > 2.5  # mean speed [m/s]
    assert np.hypot(*(poses[-1, :2] - config.start[:2])) < 1.5
    res = mission.result()
    assert res['laps_completed'] == 1 and res['state'] == 'FINISH'
    # FINISH stays stopped
    assert mission.tick(1e3, poses[-1]).speed == 0.0


@needs(ROOM_MAP)
def test_no_loop_finishes_with_an_error():
    mission = LapMission(MainConfig(start_x=0.0, start_y=0.0), seeded_rng(0))
    rot = RotatedMap.from_occupancy(load_map(ROOM_MAP))
    assert not mission.plan(rot)
    assert mission.state == State.FINISH
    assert 'no loop' in mission.error
    assert mission.tick(0.0, np.zeros(3)).speed == 0.0


def test_extrapolator_composes_odometry():
    ex = PoseExtrapolator()
    assert ex.current(np.zeros(3)) is None
    map_to_odom = np.array([1.0, -2.0, 0.3])
    odom_then = np.array([0.5, 0.2, 0.1])
    odom_now = np.array([1.5, 0.4, 0.4])
    ex.on_amcl(compose(map_to_odom, odom_then), odom_then)
    np.testing.assert_allclose(ex.current(odom_now), compose(map_to_odom, odom_now), atol=1e-12)
    np.testing.assert_allclose(ex.current(None), compose(map_to_odom, odom_then), atol=1e-12)
    relocated = np.array([4.0, 1.0, -1.0])
    ex.on_amcl(relocated, None)                  # a pose without odometry: used as it is, not the old offset
    np.testing.assert_allclose(ex.current(odom_now), relocated)


def test_config_errors():
    with pytest.raises(ValueError, match='laps'):
        MainConfig(laps=0).validate()
    with pytest.raises(ValueError, match='v_max'):
        MainConfig(v_max=-1.0).validate()


def test_the_path_follows_the_cars_own_curvature_limit():
    from project4.planning.polyline import closed_curvature
    rot = RotatedMap.from_occupancy(load_map(COURSE_MAP))
    sharper = MainConfig(max_alpha=0.25, kappa_max=0.7).validate()     # kappa_limit 0.79 1/m
    mission = LapMission(sharper, seeded_rng(0))
    assert mission.plan(rot), mission.error
    assert np.abs(closed_curvature(mission.circuit.path)[0]).max() <= sharper.kappa_limit
    # kappa_limit 0.51 < kappa_max 0.55, and a car that steers no more (max_steering - steering_margin =
    # max_alpha: no fallback): the band's taut line bends the course's corners above 0.51 1/m, the
    # minimum-curvature line of the corridor (max |kappa| ~0.3 1/m) does not
    longer = MainConfig(wheelbase=0.4, max_steering=0.25).validate()
    assert longer.smoothing_config().kappa_max == longer.kappa_limit
    mission = LapMission(longer, seeded_rng(0))
    assert mission.plan(rot), mission.error
    assert not mission.circuit.fallback
    assert np.abs(closed_curvature(mission.circuit.path)[0]).max() <= longer.kappa_limit


def test_replans_after_being_pushed_off_the_path():
    """The car is moved 1.2 m off its path mid-lap: slam_main plans a detour back and still finishes."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    config = MainConfig(laps=1)
    grid = load_map(COURSE_MAP)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(grid))
    sim = Simulator(dataclasses.replace(SimulatorConfig(), num_beams=9), grid, seeded_rng(0))
    pushed = False
    for k in range(int(60 * config.rate)):
        pose = sim.pose
        if not pushed and pose[1] < -12.0 and 1.0 < pose[0] < 1.5:  # along the bottom straight
            assert sim.teleport(np.array([pose[0], pose[1] + 1.2, pose[2]]))
            pushed = True
            continue
        cmd = mission.tick(k / config.rate, pose)
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        sim.advance(1.0 / config.rate)
        if mission.state == State.FINISH:
            break
    assert pushed
    assert mission.replans >= 1
    assert mission.state == State.FINISH and mission.laps_completed() == 1
    assert sim.collisions == 0


def test_braking_gets_the_profiles_deceleration():
    """The car ramps its speed at most at the acceleration sent: while the commanded speed falls the mission
    sends a_decel, so the car brakes as hard as the speed profile planned (sending cmd_accel, 4 m/s^2, would
    brake more weakly than the profile's 4.8 m/s^2)."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    config = MainConfig(laps=1)
    grid = load_map(COURSE_MAP)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(grid)), mission.error
    sim = Simulator(dataclasses.replace(SimulatorConfig(), initial_pose_x=config.start_x,
                                        initial_pose_y=config.start_y, initial_pose_a=config.start_yaw,
                                        num_beams=9), grid, seeded_rng(0))
    braking = []
    for k in range(int(40.0 * config.rate)):
        cmd = mission.tick(sim.time, sim.pose)     # the simulator's clock, as ROS time is in the node
        if mission.state == State.FINISH:
            break
        before, t0 = sim.car.speed_ref, sim.time
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        sim.advance(1.0 / config.rate)
        if cmd.speed < before:
            braking.append((before - sim.car.speed_ref, min(before - cmd.speed, config.a_decel * (sim.time - t0))))
    assert mission.state == State.FINISH and sim.collisions == 0
    braking = np.array(braking)
    assert len(braking) > 60   # more than a second of braking in the lap
    # each tick of braking takes the car's speed set-point a_decel x (the time simulated) closer to the
    # command, or onto it
    np.testing.assert_allclose(braking[:, 0], braking[:, 1], atol=1e-9)


def test_the_replan_period_counts_from_the_end_of_a_slow_planning():
    """A detour planning that takes longer than replan_period and fails is not retried at the very next tick:
    the period counts from the first tick after the planning (the caller's clock moved on while it ran)."""
    config = MainConfig(laps=1, replan_period=0.2)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
    on, ahead = mission.pursuit.point_at(5.0), mission.pursuit.point_at(5.1)
    heading = np.arctan2(*(ahead - on)[::-1])
    mission.tick(0.0, np.array([on[0], on[1], heading]))
    mission._plan_detour = lambda pose: None    # every planning fails
    off = np.array([on[0] + 1.2 * np.sin(heading), on[1] - 1.2 * np.cos(heading), heading])  # 1.2 m to the right
    # the planning at 1.0 took 0.5 s: the next tick comes at 1.5
    for t in (1.0, 1.5, 1.6, 1.75):
        mission.tick(t, off)
    # planned at 1.0; at 1.5 (its end) and 1.6 (0.1 s after) not; at 1.75 (0.25 s after) again
    assert mission.replans == 2


def test_a_stop_while_running_brakes_and_the_ramp_model_follows_it():
    """After stops (no pose, or the node's fallback after a failed step) the mission knows the car slowed
    down: a slower command afterwards is speeding up (cmd_accel), not braking (a_decel)."""
    config = MainConfig(laps=1)

    def running():
        mission = LapMission(config, seeded_rng(0))
        assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
        mission._plan_detour = lambda pose: None          # off the path: lost_speed, no detour
        on, ahead = mission.pursuit.point_at(5.0), mission.pursuit.point_at(5.1)
        heading = np.arctan2(*(ahead - on)[::-1])
        for k in range(120):                               # 2 s of commands: the set-point ramps up
            assert mission.tick(k / 60, np.array([on[0], on[1], heading])).speed > 2.0
        off = np.array([on[0] + 1.2 * np.sin(heading), on[1] - 1.2 * np.cos(heading), heading])
        return mission, off

    mission, off = running()
    slower = mission.tick(2.0, off)                        # at most lost_speed while the car is still fast
    assert 0.0 < slower.speed <= config.lost_speed and slower.acceleration == config.a_decel
    mission, off = running()
    stops = [mission.stop(2.0 + k / 60) for k in range(1, 120)] + [mission.tick(4.0, None)]   # 2 s of stops
    assert all(d.speed == 0.0 for d in stops) and stops[0].acceleration == config.a_decel
    again = mission.tick(4.1, off)
    assert 0.0 < again.speed <= config.lost_speed and again.acceleration == config.cmd_accel


def test_untrusted_poses_stop_the_car_and_each_stop_is_counted():
    """No trusted pose before the start: the car waits (not a stop); while running each loss of the pose stops
    it (counted once per loss) and it drives on when the pose comes back."""
    mission = LapMission(MainConfig(laps=1), seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
    on, ahead = mission.pursuit.point_at(5.0), mission.pursuit.point_at(5.1)
    pose = np.array([on[0], on[1], np.arctan2(*(ahead - on)[::-1])])
    assert all(mission.tick(k / 60, None).speed == 0.0 for k in range(30))     # waiting for a trusted pose
    assert mission.pose_stops == 0
    assert mission.tick(0.5, pose).speed > 0.0
    assert mission.tick(0.6, None).speed == 0.0 and mission.tick(0.7, None).speed == 0.0
    assert mission.tick(0.8, pose).speed > 0.0
    assert mission.tick(0.9, None).speed == 0.0
    assert mission.pose_stops == 2 and mission.result()['pose_stops'] == 2


def test_set_config_takes_new_speed_limits_at_the_next_tick_and_keeps_the_place():
    """A live reconfiguration: a lower v_max caps the next command, the progress along the path goes on."""
    config = MainConfig(laps=1)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
    on, ahead = mission.pursuit.point_at(5.0), mission.pursuit.point_at(5.1)
    pose = np.array([on[0], on[1], np.arctan2(*(ahead - on)[::-1])])
    fast = [mission.tick(k / 60, pose).speed for k in range(60)][-1]
    assert fast > 2.0
    index = mission.pursuit.index
    mission.set_config(dataclasses.replace(config, v_max=1.5, v_min=0.5, lookahead_max=1.0))
    assert mission.pursuit.speeds.max() <= 1.5 + 1e-9
    assert mission.tick(1.0, pose).speed <= 1.5 + 1e-9
    assert mission.pursuit.index == index and mission.state == State.RUNNING
    assert mission.pursuit.config.ld_max == 1.0
    with pytest.raises(ValueError, match='v_min'):
        mission.set_config(dataclasses.replace(config, v_max=1.0, v_min=2.0))
    assert mission.config.v_max == 1.5          # a refused config changes nothing
