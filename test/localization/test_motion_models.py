"""Sampled motion against the analytic mean and variance of each of amcl's four odometry models."""
import numpy as np
import pytest

from project4.geometry import relative, wrap_angle
from project4.localization import AmclConfig, make_odometry_model
from project4.localization.motion_models import DiffModel
from project4.testing import seeded_rng

N = 100_000
ALPHAS = dict(odom_alpha1=0.05, odom_alpha2=0.02, odom_alpha3=0.04, odom_alpha4=0.03, odom_alpha5=0.02)
OLD = np.array([1.0, -2.0, 0.4])
NEW = np.array([1.6, -1.5, 0.9])
START = np.array([3.0, 1.0, -1.0])   # particles start here (map frame), not at the odom pose


def _samples(kind, rng_seed=1):
    model = make_odometry_model(AmclConfig(odom_model_type=kind, **ALPHAS))
    p = np.tile(START, (N, 1))
    return model, model.sample(p, OLD, NEW, seeded_rng(rng_seed))


@pytest.mark.parametrize('kind', ['diff', 'diff-corrected'])
def test_diff_models_mean_and_variance(kind):
    model, out = _samples(kind)
    d = NEW - OLD
    trans = np.hypot(d[0], d[1])
    rot1 = wrap_angle(np.arctan2(d[1], d[0]) - OLD[2])
    s_rot1, s_trans, s_rot2 = model.stddevs(OLD, NEW)
    step = out[:, :2] - START[:2]
    dist = np.hypot(step[:, 0], step[:, 1])
    heading = wrap_angle(np.arctan2(step[:, 1], step[:, 0]) - START[2])
    dth = wrap_angle(out[:, 2] - START[2])
    assert dist.mean() == pytest.approx(trans, abs=4 * s_trans / np.sqrt(N))
    assert dist.std() == pytest.approx(s_trans, rel=0.02)
    assert heading.mean() == pytest.approx(rot1, abs=4 * s_rot1 / np.sqrt(N))
    assert heading.std() == pytest.approx(s_rot1, rel=0.02)
    assert dth.mean() == pytest.approx(wrap_angle(d[2]), abs=4 * np.hypot(s_rot1, s_rot2) / np.sqrt(N))
    assert dth.var() == pytest.approx(s_rot1 ** 2 + s_rot2 ** 2, rel=0.03)


def test_corrected_diff_uses_square_root_of_variance_and_original_does_not():
    a = dict(odom_alpha1=0.05, odom_alpha2=0.02, odom_alpha3=0.04, odom_alpha4=0.03)
    orig = make_odometry_model(AmclConfig(odom_model_type='diff', **a))
    corr = make_odometry_model(AmclConfig(odom_model_type='diff-corrected', **a))
    trans = np.hypot(*(NEW - OLD)[:2])
    rot1 = abs(wrap_angle(np.arctan2(*(NEW - OLD)[1::-1]) - OLD[2]))
    rot2 = abs(wrap_angle(NEW[2] - OLD[2] - wrap_angle(np.arctan2(*(NEW - OLD)[1::-1]) - OLD[2])))
    var_trans = 0.04 * trans ** 2 + 0.03 * rot1 ** 2 + 0.03 * rot2 ** 2
    assert orig.stddevs(OLD, NEW)[1] == pytest.approx(var_trans)
    assert corr.stddevs(OLD, NEW)[1] == pytest.approx(np.sqrt(var_trans))


@pytest.mark.parametrize('kind', ['omni', 'omni-corrected'])
def test_omni_models_mean_and_variance(kind):
    model, out = _samples(kind)
    d = NEW - OLD
    trans = np.hypot(d[0], d[1])
    s_trans, s_rot, s_strafe = model.stddevs(OLD, NEW)
    bearing = wrap_angle(np.arctan2(d[1], d[0]) - OLD[2]) + START[2]
    # displacement in the frame of the odometry bearing: along = trans + noise, across = -strafe
    local = relative(np.array([*START[:2], bearing]), np.column_stack([out[:, :2], np.zeros(N)]))
    assert local[:, 0].mean() == pytest.approx(trans, abs=4 * s_trans / np.sqrt(N))
    assert local[:, 0].std() == pytest.approx(s_trans, rel=0.02)
    assert local[:, 1].mean() == pytest.approx(0.0, abs=4 * s_strafe / np.sqrt(N))
    assert local[:, 1].std() == pytest.approx(s_strafe, rel=0.02)
    dth = wrap_angle(out[:, 2] - START[2])
    assert dth.mean() == pytest.approx(d[2], abs=4 * s_rot / np.sqrt(N))
    assert dth.std() == pytest.approx(s_rot, rel=0.02)


def test_backward_motion_gets_forward_noise_and_moves_backwards():
    model = DiffModel(0.0, 0.0, 0.01, 0.0)
    model.corrected = True
    old, new = np.zeros(3), np.array([-0.5, 0.0, 0.0])   # straight backwards
    s = model.stddevs(old, new)
    assert s[1] == pytest.approx(0.1 * 0.5)      # rot1 = pi counts as 0 for the noise
    out = model.sample(np.zeros((1000, 3)), old, new, seeded_rng(0))
    assert np.mean(out[:, 0]) == pytest.approx(-0.5, abs=0.01)
    assert np.allclose(wrap_angle(out[:, 2]), 0.0, atol=1e-9)


def test_zero_motion_zero_noise_for_corrected_models():
    for kind in ('diff-corrected', 'omni-corrected'):
        model = make_odometry_model(AmclConfig(odom_model_type=kind))
        p = seeded_rng(0).normal(size=(50, 3))
        p[:, 2] = wrap_angle(p[:, 2])
        assert np.allclose(model.sample(p, OLD, OLD, seeded_rng(1)), p)


def test_unknown_model_is_an_error():
    with pytest.raises(ValueError, match='odom_model_type'):
        make_odometry_model(AmclConfig(odom_model_type='x'))
