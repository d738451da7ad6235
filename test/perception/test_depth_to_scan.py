"""Depth image -> obstacle scan in base_link: a box at known range, low obstacles seen, floor left out."""
import numpy as np
import pytest

from project4.evaluation.synthetic_depth import render_boxes
from project4.perception.config import GroundDetectionConfig
from project4.perception.depth_to_scan import DepthToScan
from project4.perception.floor_plane import optical_to_base, plane_from_mount
from project4.perception.ground_detection import GroundDetector, mount_prior
from project4.perception.pinhole import PinholeCamera
from project4.testing import seeded_rng

CAMERA = PinholeCamera.from_fov(160, 120, np.radians(58))
MOUNT = optical_to_base(0.365, 0.0, 0.12, 0.2618)


def make_scan(cfg=GroundDetectionConfig()):
    return DepthToScan(CAMERA, MOUNT, cfg.scan_angle_increment, cfg.scan_range_min, cfg.scan_range_max,
                       cfg.scan_min_height, cfg.scan_max_height)


def test_box_face_at_known_range_noiseless():
    box = np.array([[2.0, 2.3, -0.3, 0.3, 0.0, 0.04]])     # a 4 cm kerb, below the lidar's plane (0.075 m)
    frame = render_boxes(CAMERA, MOUNT, box)
    points = CAMERA.backproject(frame.depth)
    heights = plane_from_mount(MOUNT).heights(points)
    to_scan = DepthToScan(CAMERA, MOUNT, 0.005, 0.1, 8.0, 0.01, 0.5)
    scan = to_scan.scan(points, heights)
    angles = scan.angles
    inside = np.abs(angles) < np.arctan2(0.25, 2.0)
    assert np.isfinite(scan.ranges[inside]).all()
    np.testing.assert_allclose(scan.ranges[inside], 2.0 / np.cos(angles[inside]), atol=0.01)
    outside = np.abs(angles) > np.arctan2(0.35, 2.0)
    assert np.isinf(scan.ranges[outside]).all()           # the floor is no obstacle


def test_noisy_box_through_the_detector():
    cfg = GroundDetectionConfig()
    box = np.array([[1.5, 1.8, -0.2, 0.2, 0.0, 0.3]])
    frame = render_boxes(CAMERA, MOUNT, box, rng=seeded_rng(5))
    det = GroundDetector(cfg, CAMERA, seeded_rng(6))
    res = det.detect(frame.depth, mount_prior(cfg, MOUNT))
    scan = make_scan(cfg).scan(res.points, res.heights, res.mask)
    centre = np.abs(scan.angles) < np.arctan2(0.15, 1.5)
    assert np.median(scan.ranges[centre] * np.cos(scan.angles[centre])) == pytest.approx(1.5, abs=0.02)
    assert np.isinf(scan.ranges[np.abs(scan.angles) > np.arctan2(0.3, 1.5)]).mean() > 0.95


def test_scan_spans_the_camera_field_of_view():
    scan_maker = make_scan()
    span = (scan_maker.n_bins - 1) * scan_maker.angle_increment
    # the border rays through the principal point's row, pitched down 15 deg, spread wider in the xy plane
    # (pixel centres: the border columns' centres lie half a pixel inside the field of view)
    expected = 2.0 * np.arctan(CAMERA.cx / CAMERA.fx / np.cos(0.2618))
    assert expected - scan_maker.angle_increment <= span <= expected
    assert scan_maker.angle_min == pytest.approx(-span / 2, abs=1e-9)
