"""Floor plane: prior from the mount, robust fit with outliers, the gate, height/pitch/roll round trip."""
import numpy as np
import pytest

from project4.perception.floor_plane import (FloorPrior, Plane, fit_floor, height_pitch_roll,
                                             plane_from_height_pitch, plane_from_mount, optical_to_base)
from project4.testing import seeded_rng


@pytest.mark.parametrize('height, pitch, roll', [(0.12, 0.2618, 0.0), (1.3, 0.25, 0.12), (0.5, -0.1, -0.2)])
def test_height_pitch_roll_round_trip(height, pitch, roll):
    h, p, r = height_pitch_roll(plane_from_height_pitch(height, pitch, roll))
    assert (h, p, r) == pytest.approx((height, pitch, roll), abs=1e-12)


def test_mount_plane_gives_zero_height_on_the_floor():
    t = optical_to_base(0.365, 0.05, 0.12, 0.2618, 0.03, 0.1)
    plane = plane_from_mount(t)
    floor_base = np.array([[1.0, 0.2, 0.0, 1.0], [3.0, -1.0, 0.0, 1.0], [2.0, 0.0, 0.3, 1.0]])
    in_optical = (np.linalg.inv(t) @ floor_base.T).T[:, :3]
    np.testing.assert_allclose(plane.heights(in_optical), [0.0, 0.0, 0.3], atol=1e-12)
    assert plane.offset == pytest.approx(0.12)


def floor_with_outliers(rng, plane, n_floor=3000, n_out=1500, noise=0.003):
    """Points on `plane` (with noise) in front of the camera, plus boxes' points above it."""
    u = np.cross(plane.normal, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(plane.normal, u)
    foot = -plane.offset * plane.normal
    a, b = rng.uniform(-2, 2, (2, n_floor))
    floor = foot + a[:, None] * u + b[:, None] * v + rng.normal(0, noise, n_floor)[:, None] * plane.normal
    ca, cb = rng.uniform(-2, 2, (2, n_out))
    h = rng.uniform(0.05, 0.6, n_out)
    out = foot + ca[:, None] * u + cb[:, None] * v + h[:, None] * plane.normal
    return np.vstack([floor, out])


def test_fit_recovers_the_plane_among_a_third_outliers():
    rng = seeded_rng(21)
    truth = plane_from_height_pitch(0.4, 0.3, 0.05)
    points = floor_with_outliers(rng, truth)
    prior = FloorPrior(plane_from_height_pitch(0.45, 0.25, 0.0), 0.17, 0.10)
    fit = fit_floor(points, prior, rng, iterations=64, threshold=0.02)
    assert fit.status == ''
    assert fit.plane.angle_to(truth) < np.radians(0.1)
    assert abs(fit.plane.offset - truth.offset) < 0.002


def test_fit_outside_the_gate_keeps_the_prior():
    rng = seeded_rng(22)
    truth = plane_from_height_pitch(0.4, 0.3, 0.0)
    points = floor_with_outliers(rng, truth, n_out=0)
    prior = FloorPrior(plane_from_height_pitch(0.4, 0.0, 0.0), np.radians(5.0), 0.05)   # 17 deg away
    fit = fit_floor(points, prior, rng)
    assert fit.status in ('gate', 'few_points')
    assert fit.plane is prior.plane


def test_few_points_keep_the_prior():
    prior = FloorPrior(plane_from_height_pitch(0.4, 0.3), 0.2, 0.1)
    fit = fit_floor(np.full((100, 3), np.nan), prior, seeded_rng(23))
    assert fit.status == 'few_points' and fit.plane is prior.plane


def test_plane_helpers():
    p = Plane(np.array([0.0, -1.0, 0.0]), 0.5)
    assert p.heights(np.array([0.0, 0.5, 3.0])) == pytest.approx(0.0)
    np.testing.assert_allclose(p.coefficients(), [0.0, -1.0, 0.0, 0.5])
