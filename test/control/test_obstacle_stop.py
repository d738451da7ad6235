"""Obstacle stop: the corridor along the path, the stopping distance, the mission's stops, a closed loop with
a box on the path (the Box2D simulator's scans plus the box ray-cast beside them)."""
import dataclasses

import numpy as np
import pytest

from project4.control.mission import LapMission, MainConfig, State
from project4.laser_scan import LaserScan
from project4.control.obstacle_stop import corridor_samples, obstacle_ahead, scan_points, stopping_distance
from project4.maps import load_map
from project4.planning.map_rotation import RotatedMap
from project4.testing import seeded_rng
from data_paths import COURSE_MAP


def straight(length=10.0):
    """points_at of the x axis from the origin."""
    return lambda s: np.column_stack([np.clip(s, 0.0, length), np.zeros_like(s)])


def test_stopping_distance_is_the_braking_distance_plus_the_margin():
    assert stopping_distance(4.0, 4.0, 0.5) == pytest.approx(2.5)
    assert stopping_distance(-1.0, 4.0, 0.5) == pytest.approx(0.5)


def test_corridor_samples_cover_the_stretch_evenly():
    c = corridor_samples(straight(), 1.0, 2.0, step=0.05)
    assert c[0] == pytest.approx([1.0, 0.0]) and c[-1] == pytest.approx([3.0, 0.0])
    assert np.allclose(np.diff(c[:, 0]), 0.05)


def test_an_obstacle_inside_the_corridor_is_found_at_its_distance():
    c = corridor_samples(straight(), 0.0, 3.0)
    box = np.array([[2.0, y] for y in (-0.1, 0.0, 0.1)])
    assert obstacle_ahead(box, c, 0.2, min_points=3) == pytest.approx(2.0, abs=0.03)
    assert obstacle_ahead(box + [0.0, 0.35], c, 0.2) is None       # beside the corridor
    assert obstacle_ahead(box + [3.5, 0.0], c, 0.2) is None        # beyond the stopping distance
    assert obstacle_ahead(box[:2], c, 0.2, min_points=3) is None   # two points: noise
    noisy = np.vstack([box, [[np.nan, np.nan], [1.0, np.inf]]])
    assert obstacle_ahead(noisy, c, 0.2, min_points=3) == pytest.approx(2.0, abs=0.03)
    assert obstacle_ahead(np.empty((0, 2)), c, 0.2) is None
    # the nearest of two obstacles
    assert obstacle_ahead(np.vstack([box, box - [1.2, 0.0]]), c, 0.2, 3) == pytest.approx(0.8, abs=0.03)


def test_the_corridor_follows_a_bend():
    r = 2.0      # a quarter circle of radius 2 about (0, 2), from the origin heading +x
    c = corridor_samples(lambda s: np.column_stack([r * np.sin(s / r), r - r * np.cos(s / r)]), 0.0, np.pi)
    on = np.array([[r * np.sin(1.0), r - r * np.cos(1.0)]])     # on the arc, 2 m along it
    assert obstacle_ahead(on, c, 0.2) == pytest.approx(2.0, abs=0.03)
    assert obstacle_ahead(np.array([[2.0, 0.0]]), c, 0.2) is None   # straight ahead, but off the bend


def test_scan_points_place_the_readings_in_the_pose_frame():
    pose, laser = np.array([1.0, 2.0, np.pi / 2]), np.array([0.265, 0.0, 0.0])
    ranges = np.array([1.0, np.nan, 0.05, np.inf, 2.0])
    pts = scan_points(LaserScan(ranges, -np.pi / 2, np.pi / 4, 0.1, 10.0), laser, pose)
    # kept: beam 0 (-90 deg: along the map's +x from the laser at (1, 2.265)) and beam 4 (+90 deg: -x)
    np.testing.assert_allclose(pts, [[2.0, 2.265], [-1.0, 2.265]], atol=1e-12)


def running_mission(config):
    """A mission on the course map driving at speed on the first straight; returns (mission, pose, tick time)."""
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
    on, ahead = mission.pursuit.point_at(3.0), mission.pursuit.point_at(3.1)
    pose = np.array([on[0], on[1], np.arctan2(*(ahead - on)[::-1])])
    for k in range(120):     # 2 s of commands: the speed set-point ramps up
        assert mission.tick(k / 60, pose, np.empty((0, 2))).speed > 0.0
    return mission, pose, 2.0


def box_at(mission, s, width=0.3):
    """Points of a box face across the path at arc length s."""
    p, q = mission.pursuit.point_at(s), mission.pursuit.point_at(s + 0.1)
    n = np.array([-(q - p)[1], (q - p)[0]]) / np.hypot(*(q - p))
    return p + np.linspace(-width / 2, width / 2, 15)[:, None] * n


def test_the_mission_stops_for_an_obstacle_within_the_stopping_distance_and_drives_on_once_clear():
    config = MainConfig(laps=1)
    mission, pose, t = running_mission(config)
    speed = mission.tick(t, pose, np.empty((0, 2))).speed
    reach = stopping_distance(speed, config.a_decel, config.obstacle_margin)
    s_car = mission.pursuit.s[mission.pursuit.index]
    assert mission.tick(t, pose, box_at(mission, s_car + reach + 0.5)).speed > 0.0    # beyond: drive on
    stop = mission.tick(t + 0.02, pose, box_at(mission, s_car + reach - 0.3))
    assert stop.speed == 0.0 and stop.acceleration == config.a_decel
    assert mission.obstacle == pytest.approx(reach - 0.3, abs=0.1)
    # still there: stays stopped, one stop counted
    assert all(mission.tick(t + 0.02 * k, pose, box_at(mission, s_car + 1.0)).speed == 0.0 for k in range(2, 30))
    assert mission.obstacle_stops == 1
    # cleared: waits obstacle_clear_time, then drives
    t_clear = t + 0.6
    assert mission.tick(t_clear, pose, np.empty((0, 2))).speed == 0.0
    assert mission.tick(t_clear + config.obstacle_clear_time - 0.05, pose, np.empty((0, 2))).speed == 0.0
    assert mission.tick(t_clear + config.obstacle_clear_time + 0.01, pose, np.empty((0, 2))).speed > 0.0
    # a second obstacle is a second stop; no scan at all is a scan stop
    assert mission.tick(t_clear + 1.0, pose, box_at(mission, s_car + 1.0)).speed == 0.0
    assert mission.obstacle_stops == 2
    t_blind = t_clear + 2.0
    assert mission.tick(t_blind, pose, np.empty((0, 2))).speed > 0.0
    assert mission.tick(t_blind + 0.02, pose, None, blind=True).speed == 0.0
    assert mission.tick(t_blind + 0.04, pose, None, blind=True).speed == 0.0
    assert mission.tick(t_blind + 0.06, pose, np.empty((0, 2))).speed > 0.0
    res = mission.result()
    assert (res['obstacle_stops'], res['scan_stops'], res['pose_stops']) == (2, 1, 0)


def test_without_obstacle_stop_the_mission_ignores_obstacles():
    config = MainConfig(laps=1, obstacle_stop=False)
    mission, pose, t = running_mission(config)
    s_car = mission.pursuit.s[mission.pursuit.index]
    assert mission.tick(t, pose, box_at(mission, s_car + 1.0), blind=True).speed > 0.0
    assert mission.obstacle_stops == 0 and mission.scan_stops == 0


@pytest.mark.parametrize('name, value', [('car_width', 0.0), ('obstacle_margin', -0.1),
                                         ('obstacle_min_points', 0), ('scan_timeout', 0.0)])
def test_obstacle_parameters_are_checked(name, value):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(MainConfig(), **{name: value}).validate()


def box_caster(center, half, yaw):
    """A RayCaster of a box (centre (2,), half sizes (2,), yaw) whose faces look outwards."""
    from project4.sim.lidar import RayCaster
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * half @ rot.T + center
    a, b = corners, np.roll(corners, -1, axis=0)
    mid = 0.5 * (a + b) - center
    return RayCaster(a, b, mid / np.hypot(*mid.T)[:, None])


def test_a_lap_with_a_box_on_the_path_stops_before_it_and_drives_on_once_it_is_gone():
    """Closed loop on the simulator core (true pose, the simulator's scans): a 0.3 m box appears on the path
    12 m ahead of the start at 1 s and goes at 7 s. The car stops once, in front of it, and laps; the walls
    never stop it."""
    from project4.sim.config import SimulatorConfig
    from project4.sim.lidar import Lidar, LidarModel
    from project4.sim.simulator import LidarReading, Simulator
    config = MainConfig(laps=1)
    grid = load_map(COURSE_MAP)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(grid))
    sim_cfg = dataclasses.replace(SimulatorConfig(), initial_pose_x=config.start_x, initial_pose_y=config.start_y,
                                  initial_pose_a=config.start_yaw, scan_rate=20.0)
    sim = Simulator(sim_cfg, grid, seeded_rng(1))
    k_start = int(np.argmin(np.hypot(*(mission.pursuit.path - config.start[:2]).T)))
    s_box = mission.pursuit.s[k_start] + 12.0
    center, q = mission.pursuit.point_at(s_box), mission.pursuit.point_at(s_box + 0.1)
    p = center
    box = Lidar(box_caster(center, np.array([0.15, 0.15]), float(np.arctan2(*(q - p)[::-1]))),
                LidarModel(sim_cfg.num_beams, sim_cfg.angle_min, sim_cfg.angle_max, sim_cfg.range_min,
                           sim_cfg.range_max, 0.0))
    front = sim_cfg.body_length - sim_cfg.body_rear_overhang
    obstacles, gaps, speeds = np.empty((0, 2)), [], []
    for k in range(int(60.0 * config.rate)):
        t = k / config.rate
        present = 1.0 <= t < 7.0
        cmd = mission.tick(t, sim.pose, obstacles)
        sim.command(cmd.speed, cmd.steering, cmd.acceleration)
        for e in sim.advance(1.0 / config.rate):
            if isinstance(e, LidarReading):
                ranges = np.minimum(e.ranges, box.ideal_scan(e.laser_pose)) if present else e.ranges
                scan = LaserScan(ranges, sim_cfg.angle_min, (sim_cfg.angle_max - sim_cfg.angle_min)
                                 / (sim_cfg.num_beams - 1), sim_cfg.range_min, sim_cfg.range_max)
                obstacles = scan_points(scan, (sim_cfg.laser_x, sim_cfg.laser_y, 0.0), sim.pose)
        if present:
            x, y, yaw = sim.pose
            nose = np.array([x, y]) + front * np.array([np.cos(yaw), np.sin(yaw)])
            gaps.append(float(np.hypot(*(nose - center))) - 0.15)
            speeds.append(float(np.hypot(*sim.car.base_velocity()[:2])))
        if mission.state == State.FINISH:
            break
    assert mission.state == State.FINISH and not mission.error
    assert mission.laps_completed() == 1 and sim.collisions == 0
    assert mission.obstacle_stops == 1 and mission.scan_stops == 0
    assert min(gaps) > 0.1                      # stopped in front of the box (its near face)
    assert min(speeds[-60:]) < 0.05             # and stood there until it went


def test_a_stop_on_a_bend_keeps_steering_along_it():
    """Braking for no scan (pose known) steers along the path; braking for a lost pose holds the last steering:
    straight wheels on a bend would take the car into the outer wall."""
    config = MainConfig(laps=1)
    mission = LapMission(config, seeded_rng(0))
    assert mission.plan(RotatedMap.from_occupancy(load_map(COURSE_MAP)))
    curvature = np.abs(mission.circuit.kappa)
    k = int(np.argmax(curvature))                              # the sharpest bend
    s = mission.pursuit.s[k]
    on, ahead = mission.pursuit.point_at(s), mission.pursuit.point_at(s + 0.1)
    pose = np.array([on[0], on[1], np.arctan2(*(ahead - on)[::-1])])
    steer = [mission.tick(j / 60, pose, np.empty((0, 2))).steering for j in range(30)][-1]
    assert abs(steer) > 0.05
    blind = mission.tick(0.6, pose, None, blind=True)
    assert blind.speed == 0.0 and blind.steering == pytest.approx(steer, abs=0.02)
    lost = mission.tick(0.7, None)
    assert lost.speed == 0.0 and lost.steering == blind.steering
