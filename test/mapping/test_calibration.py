"""Odometry calibration recovers known distance scales and effective separation from synthetic runs."""
import numpy as np
import pytest

from project4.mapping import calibration as cal
from project4.mapping import dead_reckoning as dr
from project4.testing import seeded_rng

B, R = 0.2, 0.05


def synthetic_run(rng, n=6000, true_left=1.03, true_right=1.05, slip=1.2, noise=0.005):
    """A random-curvature drive; returns the measured wheel travel (nominal radius, ticks quantized) and a
    noisy reference trajectory at the encoder times."""
    ds = np.full(n, 0.01)                                            # 1 cm steps, 60 m
    curvature = np.repeat(rng.uniform(-2.0, 2.0, n // 200), 200)     # [1/m]
    dtheta = ds * curvature
    b_eff = slip * B
    true_l, true_r = ds - 0.5 * b_eff * dtheta, ds + 0.5 * b_eff * dtheta
    truth = dr.integrate(ds, dtheta, integration='arc')
    ticks_per_rev = 1000
    metres_per_tick = 2 * np.pi * R / ticks_per_rev
    q = lambda d: np.diff(np.floor(np.concatenate([[0], np.cumsum(d)]) / metres_per_tick)) * metres_per_tick
    meas_l, meas_r = q(true_l / true_left), q(true_r / true_right)  # what nominal-radius encoders report
    ref = truth + np.column_stack([rng.normal(0, noise, (n + 1, 2)), rng.normal(0, 0.005, n + 1)])
    return meas_l, meas_r, ref


def test_segment_increments_of_a_straight():
    ds = np.full(100, 0.05)
    ref = dr.dead_reckon(ds, ds, B)
    seg = cal.segment_increments(ds, ds, ref, segment_length=1.0)
    assert seg.left.size == 5
    np.testing.assert_allclose(seg.distance, 1.0)
    np.testing.assert_allclose(seg.turn, 0.0, atol=1e-12)


def test_recovers_scale_and_effective_separation():
    rng = seeded_rng(11)
    meas_l, meas_r, ref = synthetic_run(rng, true_left=1.04, true_right=1.04, slip=1.3)
    res = cal.calibrate(meas_l, meas_r, ref, nominal_separation=B, nominal_radius=R, ticks_per_rev=1000,
                        segment_length=2.0)
    assert res.distance_scale == pytest.approx(1.04, rel=0.01)
    assert res.slip_factor == pytest.approx(1.3, rel=0.03)
    assert res.effective_separation == pytest.approx(1.3 * B, rel=0.03)
    assert res.wheel_radius == pytest.approx(1.04 * R, rel=0.01)
    assert res.ticks_per_metre == pytest.approx(1000 / (2 * np.pi * 1.04 * R), rel=0.01)
    # the calibrated parameters dead-reckon the run far closer to the reference than the nominal ones
    nominal = dr.dead_reckon(meas_l, meas_r, B)
    fitted = dr.dead_reckon(meas_l * res.distance_scale, meas_r * res.distance_scale, B, res.slip_factor)
    err = lambda p: np.hypot(*(p[-1, :2] - ref[-1, :2]))
    assert err(fitted) < 0.2 * err(nominal)


def test_per_wheel_scales():
    rng = seeded_rng(5)
    meas_l, meas_r, ref = synthetic_run(rng, true_left=1.02, true_right=1.06, slip=1.1)
    res = cal.calibrate(meas_l, meas_r, ref, B, R, segment_length=2.0, per_wheel=True)
    assert res.left_scale == pytest.approx(1.02, rel=0.01)
    assert res.right_scale == pytest.approx(1.06, rel=0.01)
    assert res.slip_factor == pytest.approx(1.1, rel=0.03)
    single = cal.calibrate(meas_l, meas_r, ref, B, R, segment_length=2.0)
    assert res.rms_turn < single.rms_turn                          # the unequal wheels explain the turns


def test_bad_runs_raise():
    ds = np.full(100, 0.05)
    ref = dr.dead_reckon(ds, ds, B)
    with pytest.raises(cal.CalibrationError, match='does not turn'):
        cal.calibrate(ds, ds, ref, B)
    with pytest.raises(cal.CalibrationError, match='too short'):
        cal.calibrate(ds[:30], ds[:30], ref[:31], B)
    with pytest.raises(cal.CalibrationError, match='do not match'):
        cal.calibrate(ds, ds, ref[:50], B)
