"""Dead reckoning: exact wheel travel reproduces circles and straights; slip factor; gyro fusion; node steps."""
import numpy as np
import pytest

from project4.mapping import dead_reckoning as dr
from project4.testing import seeded_rng

B = 0.2


def circle_travel(radius, angle, n):
    """Per-step wheel travel (n,) for an arc of `radius` [m] (centre on the left) through `angle` [rad]."""
    dphi = angle / n
    return np.full(n, (radius - B / 2) * dphi), np.full(n, (radius + B / 2) * dphi)


@pytest.mark.parametrize('integration', ['end', 'midpoint', 'arc'])
def test_full_circle_returns_to_start_with_exact_radius(integration):
    ds_l, ds_r = circle_travel(1.5, 2 * np.pi, 2000)
    poses = dr.dead_reckon(ds_l, ds_r, B, integration=integration)
    centre = np.array([0.0, 1.5])
    radii = np.hypot(*(poses[:, :2] - centre).T)
    tol = {'end': 5e-3, 'midpoint': 1e-5, 'arc': 1e-9}[integration]
    assert np.max(np.abs(radii - 1.5)) < tol
    assert np.hypot(*poses[-1, :2]) < tol
    assert abs(dr.wrap_angle(poses[-1, 2])) < 1e-9
    assert dr.path_length(poses) == pytest.approx(2 * np.pi * 1.5, rel=1e-4)


def test_arc_rule_is_exact_for_large_steps():
    ds_l, ds_r = circle_travel(1.0, np.pi / 2, 3)          # 30 deg per step
    poses = dr.dead_reckon(ds_l, ds_r, B, integration='arc')
    np.testing.assert_allclose(poses[-1], [1.0, 1.0, np.pi / 2], atol=1e-12)
    end = dr.dead_reckon(ds_l, ds_r, B, integration='end')
    assert np.hypot(*(end[-1, :2] - [1.0, 1.0])) > 0.05       # the rule errs on coarse steps


def test_straight_line_along_initial_heading():
    ds = np.full(100, 0.01)
    poses = dr.dead_reckon(ds, ds, B, initial_pose=(1.0, 2.0, np.pi / 4))
    np.testing.assert_allclose(poses[-1], [1 + np.sqrt(0.5), 2 + np.sqrt(0.5), np.pi / 4], atol=1e-12)
    assert poses.shape == (101, 3)


def test_spin_in_place_turns_by_travel_over_half_separation():
    ds_l, ds_r = np.full(10, -0.01), np.full(10, 0.01)
    poses = dr.dead_reckon(ds_l, ds_r, B)
    np.testing.assert_allclose(poses[-1], [0, 0, 0.1 * 2 / B], atol=1e-12)


def test_slip_factor_scales_the_heading_not_the_distance():
    ds_l, ds_r = circle_travel(1.0, np.pi, 500)
    p1 = dr.dead_reckon(ds_l, ds_r, B, slip_factor=1.0, integration='arc')
    p2 = dr.dead_reckon(ds_l, ds_r, B, slip_factor=2.0, integration='arc')
    assert abs(dr.wrap_angle(p1[-1, 2] - np.pi)) < 1e-9
    assert p2[-1, 2] == pytest.approx(np.pi / 2, abs=1e-9)
    assert dr.path_length(p2) == pytest.approx(dr.path_length(p1), rel=1e-5)   # chords of finer angles
    # half the turn rate on the same path length: a radius of 2 m, ending at (2, 2)
    np.testing.assert_allclose(p2[-1, :2], [2.0, 2.0], atol=1e-9)


def test_gyro_heading_replaces_wheel_heading():
    rng = seeded_rng(3)
    n, dt = 400, 0.02
    t_steps = np.arange(n + 1) * dt
    true_rate = 0.5                                      # [rad/s], straight wheels but a turning gyro
    t_gyro = np.arange(0, n * dt + 1e-9, 0.005)
    bias = 0.03
    rate = true_rate + bias + rng.normal(0, 1e-3, t_gyro.size)
    still = t_gyro < 1.0
    rate[still] = bias + rng.normal(0, 1e-3, still.sum())
    moving = t_steps[1:] > 1.0
    ds = np.where(moving, 0.02, 0.0)
    b = dr.estimate_gyro_bias(t_gyro, rate, dr.stationary_samples(t_gyro, t_steps, ds, ds))
    assert b == pytest.approx(bias, abs=5e-4)
    dth = dr.gyro_heading_increments(t_gyro, rate, t_steps, b)
    poses = dr.dead_reckon(ds, ds, B, dtheta=dth)
    expected_turn = true_rate * (n * dt - 1.0)
    assert poses[-1, 2] == pytest.approx(dr.wrap_angle(expected_turn), abs=0.01)
    wheels_only = dr.dead_reckon(ds, ds, B)
    assert wheels_only[-1, 2] == 0.0
    assert dr.path_length(poses) == pytest.approx(dr.path_length(wheels_only), rel=1e-9)


def test_unwrap_counter_and_ticks():
    raw = np.array([65530, 65535, 3, 10, 2, 65534], dtype=float)
    np.testing.assert_allclose(dr.unwrap_counter(raw, 65536), [65530, 65535, 65539, 65546, 65538, 65534])
    assert dr.travel_from_ticks(360, 360, 0.1) == pytest.approx(2 * np.pi * 0.1)


def test_config_validate_names_the_parameter():
    dr.OdometryConfig().validate()
    with pytest.raises(ValueError, match='wheel_separation'):
        dr.OdometryConfig(wheel_separation=0.0).validate()
    with pytest.raises(ValueError, match='integration'):
        dr.OdometryConfig(integration='rk4').validate()


def test_dead_reckoner_matches_batch_and_survives_bad_input():
    cfg = dr.OdometryConfig()
    r = cfg.wheel_radius
    ds_l, ds_r = circle_travel(1.0, np.pi, 200)
    ang_l = np.concatenate([[0], np.cumsum(ds_l)]) / r
    ang_r = np.concatenate([[0], np.cumsum(ds_r)]) / r
    rec = dr.DeadReckoner(cfg)
    statuses = []
    for k, t in enumerate(np.arange(201) * 0.02):
        statuses.append(rec.update(t, ang_l[k], ang_r[k]).status)
        if k == 100:
            assert rec.update(t, np.nan, 0.0).status == 'nan'
            assert rec.update(t, ang_l[k], ang_r[k]).status == 'duplicate'
    assert statuses[0] == 'first' and set(statuses[1:]) == {''}
    batch = dr.dead_reckon(ds_l, ds_r, B)
    np.testing.assert_allclose(rec.pose, batch[-1], atol=1e-9)
    assert rec.linear_velocity == pytest.approx(ds_l[0] / 0.02 / 2 + ds_r[0] / 0.02 / 2)
    assert rec.angular_velocity == pytest.approx(np.pi / 200 / 0.02)
    cov = rec.covariance
    assert np.all(np.linalg.eigvalsh(cov) >= -1e-12) and cov[0, 0] + cov[1, 1] > 0
    pose = rec.pose.copy()
    assert rec.update(3.0, ang_l[-1], ang_r[-1]).status == 'time_backwards'
    assert rec.update(3.02, ang_l[-1] + 1e4, ang_r[-1]).status == 'jump'      # encoder reset: dropped
    np.testing.assert_allclose(rec.pose, pose)
    assert rec.update(3.04, ang_l[-1] + 1e4 + 0.2, ang_r[-1] + 0.2).status == ''
    assert rec.pose[0] != pose[0]


def test_dead_reckoner_position_wrap():
    cfg = dr.OdometryConfig(position_wrap=2 * np.pi)
    rec = dr.DeadReckoner(cfg)
    rec.update(0.0, 3.1, 3.1)
    rec.update(0.1, 3.1 + 0.2 - 2 * np.pi, 3.1 + 0.2 - 2 * np.pi)     # wrapped from +pi to -pi
    assert rec.pose[0] == pytest.approx(0.2 * cfg.wheel_radius)


def test_dead_reckoner_gyro_integration():
    cfg = dr.OdometryConfig(use_imu=True, gyro_bias_time=0.5)
    gyro = dr.GyroIntegrator(cfg)
    rec = dr.DeadReckoner(cfg)
    bias, rate = 0.02, 0.4
    t = 0.0
    for k in range(300):                       # 0.6 s standing, then 2.4 s at 0.1 m/s turning at `rate`
        t = k * 0.01
        moving = t > 0.6
        gyro.add(t, bias + (rate if moving else 0.0), stationary=rec.stationary)
        if k % 2 == 0:
            a = max(t - 0.6, 0.0) * 0.1 / cfg.wheel_radius
            rec.update(t, a, a, gyro.yaw_at(t))
    assert gyro.bias == pytest.approx(bias, abs=1e-9)
    assert rec.pose[2] == pytest.approx(rate * (t - 0.6), abs=0.02)
    assert gyro.add(t - 1.0, 0.0, False) == 'time_backwards'
    assert gyro.add(t, np.nan, False) == 'nan'


def test_gyro_started_while_turning_keeps_its_bias_and_heading():
    # the node starts while the car turns at 1 rad/s: no still sample yet, so nothing may become bias
    cfg = dr.OdometryConfig(use_imu=True, gyro_bias_time=0.5)
    gyro = dr.GyroIntegrator(cfg)
    rec = dr.DeadReckoner(cfg)
    bias, rate = 0.01, 1.0
    for k in range(200):                                     # 2 s at 0.5 m/s, turning
        t = k * 0.01
        gyro.add(t, bias + rate, stationary=rec.stationary)
        if k % 2 == 0:
            a = t * 0.5 / cfg.wheel_radius
            rec.update(t, a, a, gyro.yaw_at(t))
    assert gyro.bias == 0.0
    assert gyro.yaw == pytest.approx((bias + rate) * 1.99, abs=0.02)


def test_gyro_bias_far_off_is_relearned_once_the_wheels_stay_still():
    cfg = dr.OdometryConfig(use_imu=True, gyro_bias_time=0.5)
    gyro = dr.GyroIntegrator(cfg)
    for k in range(300):                                     # a wrong bias learnt long ago: 1 rad/s at
        gyro.add(-3.0 + k * 0.01, 1.0, stationary=k < 100)  # start-up, then a 2 s drive
    assert gyro.bias == pytest.approx(1.0)
    yaw0 = gyro.yaw
    yaws = []
    for k in range(1500):                                    # 15 s parked; the true bias is 0.02 rad/s
        gyro.add(k * 0.01, 0.02, stationary=True)
        yaws.append(gyro.yaw)
    assert gyro.bias == pytest.approx(0.02, abs=1e-3)
    assert yaws[-1] == yaws[60]                              # from 0.5 s on (the wheels' lag) no yaw at all
    assert yaws[-1] - yaw0 == pytest.approx(-0.98 * 0.5, abs=0.02)  # before: the old bias counted as a turn
