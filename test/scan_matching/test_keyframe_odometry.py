"""Keyframe odometry: thresholds, predictions, fallbacks and bad input."""
import dataclasses

import numpy as np
import pytest

from project4.geometry import compose, relative
from project4.scan_matching.config import LaserScanMatcherConfig
from project4.scan_matching.keyframe_odometry import FALLBACK, INITIALISED, MATCHED, REINITIALISED, RESET, \
    SKIPPED, KeyframeOdometry

from lsm_worlds import base_scan
from project4.testing import seeded_rng

B2L = np.array([0.265, 0.0, 0.0])
CFG = LaserScanMatcherConfig(fixed_frame='odom', epsilon_xy=1e-4, epsilon_theta=1e-4)


def drive(caster, poses, cfg=CFG, rng=None, noise=0.0, corrupt=None, **kw):
    odo = KeyframeOdometry(cfg, B2L)
    ups = []
    for k, p in enumerate(poses):
        scan = base_scan(caster, p, B2L, rng, noise)
        if corrupt is not None:
            scan = corrupt(scan, k)
        ups.append(odo.process(scan.stamped(0.025 * k), **kw))
    return odo, ups


def straight(start, step, n):
    start = np.asarray(start, dtype=float)
    return [compose(start, np.array([step * k, 0.0, 0.0])) for k in range(n)]


def test_first_scan_initialises_at_the_initial_pose(room):
    odo = KeyframeOdometry(CFG, B2L, initial_pose=(1.0, 2.0, 0.5))
    up = odo.process(base_scan(room, np.array([2.0, 2.0, 0.0]), B2L).stamped(0.0))
    assert up.status == INITIALISED and up.keyframe
    np.testing.assert_allclose(up.pose, [1.0, 2.0, 0.5])


def test_linear_keyframe_threshold(room):
    # 0.03 m per scan: 0.09 m < kf_dist_linear = 0.10 < 0.12 m, so every 4th scan is a keyframe
    poses = straight([2.0, 3.0, 0.0], 0.03, 13)
    odo, ups = drive(room, poses)
    assert [u.keyframe for u in ups] == [True] + [False, False, False, True] * 3
    assert all(u.status == MATCHED for u in ups[1:])
    truth = relative(poses[0], poses[-1])
    assert np.hypot(*(ups[-1].pose[:2] - truth[:2])) < 2e-3
    assert abs(ups[-1].velocity[0] - 0.03 / 0.025) < 0.05


def test_angular_keyframe_threshold(room):
    # 0.05 rad per scan turning in place: 0.15 < kf_dist_angular = 0.175 < 0.20
    poses = [np.array([3.0, 3.0, 0.05 * k]) for k in range(9)]
    odo, ups = drive(room, poses)
    assert [u.keyframe for u in ups] == [True, False, False, False, True, False, False, False, True]
    assert abs(ups[-1].pose[2] - 0.4) < np.radians(0.1)


def test_keyframe_distance_is_the_bases_not_the_lasers(room):
    # turning in place with the laser 0.8 m ahead: the laser moves 0.12 m in 3 scans, the base not at all
    mount = np.array([0.8, 0.0, 0.0])
    odo = KeyframeOdometry(CFG, mount)
    poses = [np.array([4.0, 3.0, 0.05 * k]) for k in range(9)]
    ups = [odo.process(base_scan(room, p, mount).stamped(0.025 * k)) for k, p in enumerate(poses)]
    assert [u.keyframe for u in ups] == [True, False, False, False, True, False, False, False, True]
    assert all(u.status == MATCHED for u in ups[1:])


def test_scan_to_scan_when_keyframe_distances_are_zero(room):
    cfg = dataclasses.replace(CFG, kf_dist_linear=0.0, kf_dist_angular=0.0)
    odo, ups = drive(room, straight([2.0, 3.0, 0.0], 0.02, 5), cfg)
    assert all(u.keyframe for u in ups)


def test_nan_inf_and_out_of_range_readings_are_ignored(room):
    rng = seeded_rng(11)

    def corrupt(scan, k):
        r = scan.ranges.copy()
        n = len(r)
        pick = rng.permutation(n)
        r[pick[:150]] = np.nan
        r[pick[150:250]] = np.inf
        r[pick[250:300]] = -np.inf
        r[pick[300:350]] = 0.01           # below range_min
        r[pick[350:400]] = 55.0           # beyond range_max
        return scan.with_ranges(r)

    poses = straight([2.0, 2.5, 0.2], 0.05, 20)
    odo, ups = drive(room, poses, rng=rng, noise=0.01, corrupt=corrupt)
    assert odo.stats.fallbacks == 0
    truth = relative(poses[0], poses[-1])
    assert np.hypot(*(ups[-1].pose[:2] - truth[:2])) < 0.01
    assert np.all(np.isfinite(ups[-1].pose_covariance))


def test_all_invalid_scan_falls_back_to_the_prediction(room):
    poses = straight([2.0, 3.0, 0.0], 0.05, 6)

    def blind(scan, k):
        return scan.with_ranges(np.full_like(scan.ranges, np.nan)) if k == 4 else scan

    odo, ups = drive(room, poses, corrupt=blind)
    assert ups[4].status == FALLBACK and odo.stats.fallbacks == 1
    # constant velocity carried it through the blind scan
    truth = relative(poses[0], poses[5])
    assert np.hypot(*(ups[5].pose[:2] - truth[:2])) < 5e-3


def test_correction_beyond_max_linear_correction_is_refused(corridor):
    cfg = dataclasses.replace(CFG, max_linear_correction=0.1, use_vel=False)
    odo = KeyframeOdometry(cfg, B2L)
    a = np.array([20.0, 1.1, 0.0])
    b = compose(a, [0.05, 0.0, 0.0])
    odo.process(base_scan(corridor, a, B2L).stamped(0.0))
    wrong = np.array([0.05, 0.2, 0.0])                  # 0.2 m sideways: the walls pull it back
    up = odo.process(base_scan(corridor, b, B2L).stamped(0.025), odom_delta=wrong)
    assert up.status == FALLBACK and odo.stats.fallbacks == 1
    assert up.reason
    np.testing.assert_allclose(up.pose, wrong, atol=1e-9)      # the prediction, not a jump


def test_correction_beyond_max_angular_correction_is_refused(room):
    cfg = dataclasses.replace(CFG, max_angular_correction_deg=2.0)
    odo = KeyframeOdometry(cfg, B2L)
    a = np.array([3.0, 3.0, 0.0])
    odo.process(base_scan(room, a, B2L).stamped(0.0))
    up = odo.process(base_scan(room, compose(a, [0.02, 0.0, 0.0]), B2L).stamped(0.025), imu_yaw_delta=0.1)
    assert up.status == FALLBACK and 'max_angular_correction_deg' in up.reason
    assert abs(up.pose[2] - 0.1) < 1e-9


def test_corridor_keeps_the_prediction_along_its_axis(corridor):
    poses = straight([15.0, 1.1, 0.0], 0.0625, 20)
    odo, ups = drive(corridor, poses, rng=seeded_rng(2), noise=0.01,
                     odom_delta=np.array([0.0625, 0.0, 0.0]))
    assert odo.stats.degenerate >= 15 and odo.stats.fallbacks == 0
    truth = relative(poses[0], poses[-1])
    assert abs(ups[-1].pose[0] - truth[0]) < 1e-4       # along: the (perfect) odometry
    assert abs(ups[-1].pose[1] - truth[1]) < 0.01       # across: the walls
    assert ups[-1].pose_covariance[0, 0] > ups[-1].pose_covariance[1, 1]


def test_beam_count_change_reinitialises(room):
    odo = KeyframeOdometry(CFG, B2L)
    a = np.array([3.0, 3.0, 0.0])
    odo.process(base_scan(room, a, B2L).stamped(0.0))
    odo.process(base_scan(room, compose(a, [0.05, 0, 0]), B2L).stamped(0.025))
    up = odo.process(base_scan(room, compose(a, [0.1, 0, 0]), B2L, beams=721).stamped(0.05))
    assert up.status == REINITIALISED and odo.stats.reinitialisations == 1
    assert abs(up.pose[0] - 0.1) < 0.01                  # constant velocity kept it moving
    up = odo.process(base_scan(room, compose(a, [0.15, 0, 0]), B2L, beams=721).stamped(0.075))
    assert up.status == MATCHED and abs(up.pose[0] - 0.15) < 0.01


def test_a_blind_scan_of_another_beam_count_keeps_the_keyframe(room):
    # a NaN scan of 100 beams between two good ones: predicted over, and the next scan is matched against
    # the old keyframe, so the prediction's error (2 intervals for 1 step here) does not stay in the pose
    odo = KeyframeOdometry(CFG, B2L)
    a = np.array([3.0, 3.0, 0.0])
    odo.process(base_scan(room, a, B2L).stamped(0.0))
    odo.process(base_scan(room, compose(a, [0.025, 0, 0]), B2L).stamped(0.05))
    blind = base_scan(room, a, B2L, beams=100).with_ranges(np.full(100, np.nan))
    up = odo.process(blind.stamped(0.1))
    assert up.status == FALLBACK and '0 valid readings: keyframe kept' in up.reason and not up.keyframe
    assert odo.stats.reinitialisations == 0
    up = odo.process(base_scan(room, compose(a, [0.05, 0, 0]), B2L).stamped(0.15))
    assert up.status == MATCHED and abs(up.pose[0] - 0.05) < 0.003


def test_time_going_backwards_resets_and_duplicates_are_skipped(room):
    odo = KeyframeOdometry(CFG, B2L)
    a = np.array([3.0, 3.0, 0.0])
    odo.process(base_scan(room, a, B2L).stamped(10.0))
    up = odo.process(base_scan(room, compose(a, [0.05, 0, 0]), B2L).stamped(10.025))
    assert up.status == MATCHED and up.pose[0] > 0.04
    assert odo.process(base_scan(room, compose(a, [0.05, 0, 0]), B2L).stamped(10.025)).status == SKIPPED
    up = odo.process(base_scan(room, a, B2L).stamped(5.0))
    assert up.status == RESET and odo.stats.resets == 1
    np.testing.assert_allclose(up.pose, 0.0)
    assert odo.process(base_scan(room, compose(a, [0.05, 0, 0]), B2L).stamped(5.025)).status == MATCHED


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match='sigma'):
        KeyframeOdometry(dataclasses.replace(CFG, sigma=-1.0))


def test_constant_velocity_carries_the_motion_through_a_featureless_corridor():
    # one box at x = 8 fixes the motion at first; past it (end walls beyond range) only the prediction
    # can: zero-motion prediction stops the car, constant velocity keeps it going
    from lsm_worlds import box_world
    world = box_world(40.0, 2.2, boxes=[(7.8, 0.2, 8.4, 0.5)])
    poses = straight([2.0, 1.2, 0.0], 0.08, 220)         # 3.2 m/s to x = 19.5
    rng = seeded_rng(4)
    scans = [base_scan(world, p, B2L, rng, 0.01) for p in poses]
    truth = relative(poses[0], poses[-1])
    errors = {}
    for use_vel in (True, False):
        odo = KeyframeOdometry(dataclasses.replace(CFG, use_vel=use_vel), B2L)
        for k, scan in enumerate(scans):
            up = odo.process(scan.stamped(0.025 * k))
        errors[use_vel] = abs(up.pose[0] - truth[0])
        if use_vel:
            assert odo.stats.degenerate > 100
    assert errors[True] < 0.15                           # 0.06 m or less; without: metres
    assert errors[False] > 1.0


def test_after_a_gap_the_correction_limit_grows_with_the_scan_periods_spanned(room):
    """A lidar silent for 0.5 s (20 periods) while the car braked: the constant-velocity prediction is 0.3 m
    off; refused after one period, the match is taken after the gap."""
    cfg = dataclasses.replace(CFG, max_linear_correction=0.1)
    poses = straight([2.0, 3.0, 0.0], 0.025, 10)       # 1 m/s at 40 Hz
    for gap, status in ((0.025, FALLBACK), (0.5, MATCHED)):
        odo = KeyframeOdometry(cfg, B2L)
        for k, p in enumerate(poses):
            odo.process(base_scan(room, p, B2L).stamped(0.025 * k))
        t = 0.025 * (len(poses) - 1) + gap
        moved = 1.0 * gap - 0.3 if gap > 0.1 else 0.025 - 0.3   # 0.3 m short of the prediction
        after = compose(poses[-1], [moved, 0.0, 0.0])
        up = odo.process(base_scan(room, after, B2L).stamped(t))
        assert up.status == status, up.reason
        if status == MATCHED:
            assert np.hypot(*(up.pose[:2] - relative(poses[0], after)[:2])) < 0.02


def test_after_a_gap_a_car_that_braked_is_found_along_the_predicted_translation(room):
    """1 s without scans at 1 m/s while the car braked to 0.3 m of travel: the constant-velocity guess (1 m) is
    too far for the match; the guesses along it find the car."""
    poses = straight([1.5, 3.0, 0.0], 0.025, 10)
    odo = KeyframeOdometry(CFG, B2L)
    for k, p in enumerate(poses):
        odo.process(base_scan(room, p, B2L).stamped(0.025 * k))
    after = compose(poses[-1], [0.3, 0.0, 0.0])
    up = odo.process(base_scan(room, after, B2L).stamped(0.025 * (len(poses) - 1) + 1.0))
    assert up.status == MATCHED, up.reason
    assert np.hypot(*(up.pose[:2] - relative(poses[0], after)[:2])) < 0.02
