"""LapMission closed loop on the simulator core (ground-truth pose, offline), the extrapolator, errors."""
import dataclasses
import os

import numpy as np
import pytest

from project4.control.mission import LapMission, MainConfig, PoseExtrapolator, State
from project4.geometry import compose
from project4.maps import load_map
from project4.planning.map_rotation import RotatedMap

COURSE = os.path.join(os.path.dirname(__file__), '..', '..', '..', 'shared', 'data', 'course')


def drive(yaml_path, config, max_time=60.0, seed=0):
    """Run the mission on the Box2D simulator with its true pose at 60 Hz; returns (mission, sim, poses)."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    grid = load_map(yaml_path)
    mission = LapMission(config, np.random.default_rng(seed))
    assert mission.plan(RotatedMap.from_occupancy(grid)), mission.error
    sim_cfg = dataclasses.replace(SimulatorConfig(), initial_pose_x=config.start_x, initial_pose_y=config.start_y,
                                  initial_pose_a=config.start_yaw, num_beams=9)
    sim = Simulator(sim_cfg, grid, np.random.default_rng(seed))
    poses = []
    for k in range(int(max_time * config.rate)):
        cmd = mission.tick(k / config.rate, sim.pose)
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        sim.advance(1.0 / config.rate)
        poses.append(sim.pose)
        if mission.state == State.FINISH:
            break
    return mission, sim, np.array(poses)


def test_one_lap_on_the_course_map():
    config = MainConfig(laps=1)
    mission, sim, poses = drive(os.path.join(COURSE, 'mymap.yaml'), config)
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


def test_no_loop_finishes_with_an_error():
    mission = LapMission(MainConfig(start_x=0.0, start_y=0.0), np.random.default_rng(0))
    rot = RotatedMap.from_occupancy(load_map(os.path.join(COURSE, 'room', 'room.yaml')))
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


def test_config_errors():
    with pytest.raises(ValueError, match='laps'):
        MainConfig(laps=0).validate()
    with pytest.raises(ValueError, match='v_max'):
        MainConfig(v_max=-1.0).validate()


def test_replans_after_being_pushed_off_the_path():
    """The car is moved 1.2 m off its path mid-lap: slam_main plans a detour back and still finishes."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.simulator import Simulator
    config = MainConfig(laps=1)
    grid = load_map(os.path.join(COURSE, 'mymap.yaml'))
    mission = LapMission(config, np.random.default_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(grid))
    sim = Simulator(dataclasses.replace(SimulatorConfig(), num_beams=9), grid, np.random.default_rng(0))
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
