import math

import pytest

from project4.localization import AmclConfig


def test_defaults_are_ros_amcl_defaults():
    c = AmclConfig()
    assert (c.min_particles, c.max_particles, c.kld_err, c.kld_z) == (100, 5000, 0.01, 0.99)
    assert (c.update_min_d, c.update_min_a, c.resample_interval) == (0.2, math.pi / 6, 2)
    assert (c.laser_z_hit, c.laser_z_short, c.laser_z_max, c.laser_z_rand) == (0.95, 0.1, 0.05, 0.05)
    assert (c.laser_sigma_hit, c.laser_lambda_short, c.laser_likelihood_max_dist) == (0.2, 0.1, 2.0)
    assert (c.laser_max_beams, c.laser_model_type, c.odom_model_type) == (30, 'likelihood_field', 'diff')
    assert c.initial_cov_aa == pytest.approx((math.pi / 12) ** 2)
    assert (c.odom_frame_id, c.base_frame_id, c.global_frame_id, c.tf_broadcast) == ('odom', 'base_link', 'map', True)
    assert c.validate() is c


@pytest.mark.parametrize('change, name', [
    (dict(odom_model_type='ackermann'), 'odom_model_type'),
    (dict(laser_model_type='ray'), 'laser_model_type'),
    (dict(min_particles=600, max_particles=500), 'max_particles'),
    (dict(min_particles=0), 'min_particles'),
    (dict(kld_err=0.0), 'kld_err'),
    (dict(laser_sigma_hit=-0.1), 'laser_sigma_hit'),
    (dict(laser_z_hit=1.5), 'laser_z_hit'),
    (dict(resample_interval=0), 'resample_interval'),
    (dict(odom_alpha3=float('nan')), 'odom_alpha3'),
    (dict(recovery_alpha_fast=2.0), 'recovery_alpha_fast'),
    (dict(laser_max_beams=1), 'laser_max_beams'),
    (dict(base_frame_id='odom'), 'odom_frame_id'),
    (dict(laser_min_range=5.0, laser_max_range=2.0), 'laser_max_range'),
])
def test_impossible_values_name_the_parameter(change, name):
    with pytest.raises(ValueError, match=name):
        AmclConfig(**change).validate()


def test_unknown_model_message_lists_the_choices():
    with pytest.raises(ValueError, match='diff-corrected'):
        AmclConfig(odom_model_type='Diff').validate()


def test_own_fields_name_real_parameters_that_ros_amcl_lacks():
    from dataclasses import fields
    from project4.localization.config import OWN_FIELDS
    names = {f.name for f in fields(AmclConfig)}
    assert set(OWN_FIELDS) <= names and len(set(OWN_FIELDS)) == len(OWN_FIELDS)
    # a few of ROS amcl's own names must not be counted as ours
    assert not {'laser_z_hit', 'recovery_alpha_slow', 'kld_err', 'odom_model_type'} & set(OWN_FIELDS)
