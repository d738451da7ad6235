"""Pure pursuit and the speed profile, closed loop with a simple kinematic bicycle."""
import numpy as np
import pytest

from project4.control.pure_pursuit import PurePursuit, PurePursuitConfig
from project4.control.speed_profile import (CAR_ACCEL, CAR_DECEL, CAR_GRIP, CAR_V_MAX, SpeedProfileConfig,
                                            speed_profile)
from project4.testing import seeded_rng

L = 0.325


def simulate(controller, pose, steps, dt=1 / 60, remaining=None, tau=0.15):
    """Kinematic bicycle (rear axle) with a first-order speed lag tau [s]; returns poses, speeds, commands."""
    pose = np.array(pose, float)
    v = 0.0
    poses, speeds, cmds = [], [], []
    for k in range(steps):
        rem = None if remaining is None else remaining(controller, pose)
        cmd = controller.command(pose, v, rem)
        v += (cmd.speed - v) * min(1.0, dt / tau)
        pose = pose + dt * np.array([v * np.cos(pose[2]), v * np.sin(pose[2]), v * np.tan(cmd.steering) / L])
        poses.append(pose.copy())
        speeds.append(v)
        cmds.append(cmd)
    return np.array(poses), np.array(speeds), cmds


def test_tracks_a_circle():
    r = 3.0
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    path = np.column_stack([r * np.cos(t), r * np.sin(t)])
    speed_cfg = SpeedProfileConfig(v_max=5.0, a_lat_max=3.0)
    pp = PurePursuit(path, PurePursuitConfig(), speed_cfg)
    poses, speeds, cmds = simulate(pp, (r + 0.4, -0.5, np.pi / 2), 60 * 20)
    radial = np.hypot(poses[:, 0], poses[:, 1]) - r
    late = slice(len(poses) // 2, None)
    assert np.abs(radial[late]).max() < 0.1
    v_expect = np.sqrt(3.0 / (1 / r))
    assert np.mean(speeds[late]) == pytest.approx(v_expect, rel=0.15)
    assert cmds[-1].progress > 2 * 2 * np.pi * r  # more than two laps, counted by progress
    assert pp.laps >= 2


def test_a_pose_jump_across_the_loop_finds_the_path_again():
    # a long thin loop (two straights 6 m apart): the pose jumps to the other straight, as when
    # localization recovers; the nearest point must be found there, not kept near the old one
    top = np.column_stack([np.linspace(-10, 10, 201), np.full(201, 3.0)])
    bottom = np.column_stack([np.linspace(10, -10, 201), np.full(201, -3.0)])
    pp = PurePursuit(np.vstack([top, bottom]), PurePursuitConfig(), SpeedProfileConfig(v_max=3.0))
    before = pp.command(np.array([0.0, 3.0, 0.0]), 1.0)
    cmd = pp.command(np.array([-0.5, -3.1, np.pi]), 1.0)
    assert cmd.lateral_error < 0.15
    assert np.hypot(*(pp.path[pp.index] - [-0.5, -3.0])) < 0.15
    assert pp.laps == 0 and cmd.progress == pytest.approx(before.progress)   # a jump is no progress
    after = pp.command(np.array([-1.5, -3.0, np.pi]), 1.0)                    # then it counts on from there
    assert after.progress == pytest.approx(before.progress + 1.0, abs=0.15)


def test_tracks_a_straight_line_and_stops_at_its_end():
    path = np.column_stack([np.linspace(0, 20, 201), np.zeros(201)])
    pp = PurePursuit(path, closed=False, speed_config=SpeedProfileConfig(v_max=3.0))
    poses, speeds, _ = simulate(pp, (0.0, 0.6, 0.3), 60 * 15)
    reach = np.flatnonzero(poses[:, 0] > 5.0)[0]
    assert np.abs(poses[reach:, 1]).max() < 0.05
    assert abs(poses[-1, 0] - 20.0) < 0.5
    assert speeds[-1] < 0.6


def test_speed_profile_limits():
    kappa = np.r_[np.zeros(100), np.full(20, 1.0), np.zeros(100)]
    cfg = SpeedProfileConfig(v_max=5.0, a_lat_max=4.0, a_accel=2.0, a_decel=3.0)
    v = speed_profile(kappa, 0.1, cfg, closed=False)
    assert np.all(v[100:120] <= 2.0 + 1e-9)
    dv2 = np.diff(v ** 2)
    assert np.all(dv2 <= 2 * 2.0 * 0.1 + 1e-9)
    assert np.all(-dv2 <= 2 * 3.0 * 0.1 + 1e-9)
    assert v.max() == pytest.approx(5.0)
    closed = speed_profile(kappa, 0.1, cfg, closed=True)
    assert (closed[-1] ** 2 - closed[0] ** 2) <= 2 * 3.0 * 0.1 + 1e-9  # braking across the seam too


def combined_acceleration(v, kappa, ds):
    """Per segment k -> k+1 of a profile v (M,): sqrt(a_x^2 + a_y^2) [m/s^2], a_x from the change of v^2 over ds
    and a_y the larger of the two ends' v^2 |kappa|."""
    a_x = np.diff(v ** 2) / (2 * ds)
    a_y = np.maximum(v[:-1] ** 2 * np.abs(kappa[:-1]), v[1:] ** 2 * np.abs(kappa[1:]))
    return np.hypot(a_x, a_y)


def test_speed_profile_stays_within_the_friction_circle():
    """Braking into and speeding out of a bend: the profile's longitudinal and lateral acceleration together
    stay within the circle of radius a_lat_max (up to the discretization); with independent limits they do not."""
    ds = 0.02
    s = np.arange(0, 30, ds)
    kappa = np.interp(s, [0, 10, 12, 18, 20, 30], [0, 0, 0.5, 0.5, 0, 0])  # a bend eased in and out over 2 m
    cfg = SpeedProfileConfig(v_max=6.0, a_lat_max=4.0, a_accel=3.0, a_decel=3.5)
    v = speed_profile(kappa, ds, cfg, closed=False)
    assert combined_acceleration(v, kappa, ds).max() <= 4.0 * 1.02
    assert np.all(v <= np.sqrt(4.0 / np.maximum(kappa, 1e-9)) + 1e-9)
    dv2 = np.diff(v ** 2)
    assert np.all(dv2 <= 2 * 3.0 * ds + 1e-9) and np.all(-dv2 <= 2 * 3.5 * ds + 1e-9)
    independent = speed_profile(kappa, ds, SpeedProfileConfig(v_max=6.0, a_lat_max=4.0, a_accel=3.0, a_decel=3.5,
                                                              friction_circle=False), closed=False)
    assert combined_acceleration(independent, kappa, ds).max() > 4.0 * 1.1
    assert np.all(v <= independent + 1e-9)


def test_the_car_limits_are_the_simulated_cars():
    """speed_profile's CAR_* constants name the simulator's car: its defaults must not drift apart."""
    from project4.sim.config import SimulatorConfig
    sim = SimulatorConfig()
    assert CAR_V_MAX == sim.max_speed and CAR_ACCEL == sim.max_accel and CAR_DECEL == sim.max_decel
    assert CAR_GRIP == pytest.approx(sim.tire_friction * sim.gravity)


def test_lateral_error_is_the_distance_to_the_path_between_its_points():
    path = np.column_stack([np.arange(0.0, 20.0, 0.2), np.zeros(100)])
    pp = PurePursuit(path, closed=False, speed_config=SpeedProfileConfig(v_max=3.0))
    assert pp.command(np.array([5.1, 0.0, 0.0]), 0.0).lateral_error == pytest.approx(0.0, abs=1e-9)
    pp.reset(np.array([5.1, 0.0, 0.0]))
    assert pp.command(np.array([5.1, 0.07, 0.0]), 0.0).lateral_error == pytest.approx(0.07, abs=1e-9)


def test_a_lateral_error_within_the_tolerance_costs_no_speed():
    path = np.column_stack([np.arange(0.0, 60.0, 0.2), np.zeros(300)])
    cfg = PurePursuitConfig(error_tolerance=0.1, error_slowdown=0.6)
    speeds = {}
    for off in (0.0, 0.08, 0.4):
        pp = PurePursuit(path, cfg, SpeedProfileConfig(v_max=3.0), closed=False)
        pp.reset(np.array([10.0, off, 0.0]))
        speeds[off] = pp.command(np.array([10.0, off, 0.0]), 3.0).speed
    assert speeds[0.0] == pytest.approx(3.0)
    assert speeds[0.08] == pytest.approx(3.0, rel=0.005)      # only the target's bearing (cos 0.04 rad)
    assert speeds[0.4] <= 3.0 / (1 + 0.3 / 0.6) + 1e-9


def test_the_curvature_feedforward_follows_a_bend_closer_than_plain_pure_pursuit():
    """A straight into a 2 m radius half circle and out again at 2.5 m/s: plain pure pursuit cuts in where the
    curvature changes within its look-ahead, the feedforward steers the path's curvature at the car."""
    straight = np.column_stack([np.arange(-10.0, 0.0, 0.1), np.zeros(100)])
    ang = np.arange(0.0, np.pi, 0.05)
    bend = np.column_stack([2.0 * np.sin(ang), 2.0 - 2.0 * np.cos(ang)])
    back = np.column_stack([np.arange(0.0, -10.0, -0.1), np.full(100, 4.0)])
    path = np.vstack([straight, bend, back])
    errors = {}
    for ff in (True, False):
        pp = PurePursuit(path, PurePursuitConfig(feedforward=ff), SpeedProfileConfig(v_max=2.5, a_lat_max=10.0),
                         closed=False)
        poses, _, cmds = simulate(pp, (-10.0, 0.0, 0.0), 60 * 10)
        errors[ff] = max(c.lateral_error for c in cmds[60:])
        assert poses[-1, 0] < -5.0 and abs(poses[-1, 1] - 4.0) < 0.1   # both drive it to the end
    assert errors[True] < 0.4 * errors[False]
    assert errors[True] < 0.03


def test_bad_input():
    with pytest.raises(ValueError, match='pose'):
        PurePursuit(seeded_rng(0).random((10, 2))).command([np.nan, 0, 0], 0.0)
    with pytest.raises(ValueError, match='path'):
        PurePursuit(np.zeros((2, 2)))
    with pytest.raises(ValueError, match='a_lat_max'):
        SpeedProfileConfig(a_lat_max=0.0).validate()


def test_points_at_interpolates_wraps_a_loop_and_clamps_an_open_path():
    side = np.linspace(0.0, 4.0, 9)[:-1]
    square = np.vstack([np.column_stack([side, 0 * side]), np.column_stack([4 + 0 * side, side]),
                        np.column_stack([4 - side, 4 + 0 * side]), np.column_stack([0 * side, 4 - side])])
    loop = PurePursuit(square)
    np.testing.assert_allclose(loop.points_at([1.0, 5.25, 17.0, -1.0]), [[1, 0], [4, 1.25], [1, 0], [0, 1]],
                               atol=1e-12)
    np.testing.assert_allclose(loop.point_at(5.25), [4, 1.25], atol=1e-12)
    line = PurePursuit(square[:17], closed=False)      # 8 m: the first two sides
    np.testing.assert_allclose(line.points_at([-1.0, 6.0, 20.0]), [[0, 0], [4, 2], [4, 4]], atol=1e-12)
