"""The scan matcher's parameters: laser_scan_matcher's names, checks, and the shipped YAML."""
import dataclasses
import os

import pytest

from project4.scan_matching.config import ACCEPTED_WITHOUT_EFFECT, LaserScanMatcherConfig
from project4.scan_matching.evaluation import load_yaml_config

UPSTREAM = ('base_frame', 'fixed_frame', 'use_imu', 'use_odom', 'use_vel', 'use_cloud_input', 'kf_dist_linear',
            'kf_dist_angular', 'publish_tf', 'publish_pose', 'publish_pose_stamped',
            'publish_pose_with_covariance', 'publish_pose_with_covariance_stamped', 'max_iterations',
            'max_correspondence_dist', 'max_angular_correction_deg', 'max_linear_correction', 'epsilon_xy',
            'epsilon_theta', 'outliers_maxPerc', 'outliers_adaptive_order', 'outliers_adaptive_mult',
            'use_corr_tricks', 'orientation_neighbourhood', 'use_point_to_line_distance',
            'do_compute_covariance', 'sigma', 'restart', 'clustering_threshold', 'do_alpha_test',
            'do_visibility_test', 'outliers_remove_doubles', 'use_ml_weights', 'use_sigma_weights')


def test_upstream_names_and_defaults():
    names = LaserScanMatcherConfig.parameter_names()
    assert set(UPSTREAM) <= set(names)
    assert set(ACCEPTED_WITHOUT_EFFECT) <= set(names)
    c = LaserScanMatcherConfig()
    assert (c.kf_dist_linear, c.kf_dist_angular, c.max_iterations, c.max_correspondence_dist) == (0.10, 0.175, 10, 0.3)
    assert (c.max_angular_correction_deg, c.max_linear_correction, c.sigma) == (45.0, 0.5, 0.01)
    assert (c.outliers_adaptive_order, c.outliers_adaptive_mult, c.outliers_maxPerc) == (0.7, 2.0, 0.9)


@pytest.mark.parametrize('name,value', [('sigma', 0.0), ('kf_dist_linear', -1.0), ('max_iterations', 0),
                                        ('outliers_adaptive_order', 1.5), ('max_linear_correction', float('nan')),
                                        ('position_covariance', (1.0, 2.0))])
def test_validate_names_the_bad_parameter(name, value):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(LaserScanMatcherConfig(), **{name: value}).validate()


def test_shipped_yaml_loads():
    path = os.path.join(os.path.dirname(__file__), '..', '..', 'config', 'laser_scan_matcher.yaml')
    c = load_yaml_config(path)
    assert c.fixed_frame == 'odom' and c.base_frame == 'base_link'
