"""Ground detection on synthetic frames: precision, recall, plane; bad input; config validation."""
import dataclasses

import numpy as np
import pytest

from project4.evaluation.synthetic_depth import LABEL_FLOOR, default_boxes, render_boxes
from project4.perception.config import GroundDetectionConfig
from project4.perception.floor_plane import optical_to_base
from project4.perception.ground_detection import GroundDetector, dominant_plane_prior, mount_prior
from project4.perception.pinhole import PinholeCamera
from project4.testing import seeded_rng

CAMERA = PinholeCamera.from_fov(320, 240, np.radians(58))


@pytest.mark.parametrize('pitch_error', [0.0, 0.05])
def test_synthetic_frame_precision_recall_and_plane(pitch_error):
    cfg = GroundDetectionConfig()
    mount = optical_to_base(cfg.camera_x, 0.0, cfg.camera_height, cfg.camera_pitch)
    frame = render_boxes(CAMERA, mount, default_boxes(), rng=seeded_rng(11))
    det = GroundDetector(cfg, CAMERA, seeded_rng(12))
    prior_cfg = dataclasses.replace(cfg, camera_pitch=cfg.camera_pitch + pitch_error, camera_height=0.15)
    res = det.detect(frame.depth, mount_prior(prior_cfg))      # a prior 3 cm and 3 deg off
    gt = (frame.labels == LABEL_FLOOR) & np.isfinite(frame.depth)
    tp = np.count_nonzero(res.mask & gt)
    assert tp / np.count_nonzero(res.mask) > 0.98
    assert tp / np.count_nonzero(gt) > 0.98
    assert res.status == ''
    assert res.height == pytest.approx(cfg.camera_height, abs=0.005)
    assert res.pitch == pytest.approx(cfg.camera_pitch, abs=np.radians(0.3))
    assert res.roll == pytest.approx(0.0, abs=np.radians(0.3))
    assert 0.5 < res.inlier_share < 1.0


def test_nan_image_keeps_the_prior_and_finds_no_ground():
    cfg = GroundDetectionConfig()
    det = GroundDetector(cfg, CAMERA, seeded_rng(13))
    prior = mount_prior(cfg)
    res = det.detect(np.full((240, 320), np.nan, np.float32), prior)
    assert res.status == 'few_points' and not res.mask.any() and res.inlier_share == 0.0
    assert res.height == pytest.approx(cfg.camera_height)


def test_wrong_size_is_an_error():
    det = GroundDetector(GroundDetectionConfig(), CAMERA, seeded_rng(14))
    with pytest.raises(ValueError, match='320x240'):
        det.detect(np.ones((120, 160), np.float32), mount_prior(GroundDetectionConfig()))


@pytest.mark.parametrize('name, value', [('max_ground_angle', 0.0), ('max_ground_height', -0.1),
                                         ('normal_radius', 0), ('depth_format', 'mm'),
                                         ('scan_max_height', 0.01), ('camera_height', -0.2)])
def test_validate_names_the_parameter(name, value):
    with pytest.raises(ValueError, match=name):
        dataclasses.replace(GroundDetectionConfig(), **{name: value}).validate()


def test_dominant_plane_prior_without_a_mount():
    """A hand-held camera 1.3 m up, pitched 20 deg and rolled 5 deg, over a floor with a table-like box in
    the lower half: the dominant-plane prior finds the floor, and the detector then fits it."""
    cfg = GroundDetectionConfig()
    mount = optical_to_base(0.0, 0.0, 1.3, np.radians(20.0), np.radians(5.0))
    table = np.array([[1.8, 2.6, -0.6, 0.4, 0.0, 0.75]])
    frame = render_boxes(CAMERA, mount, table, rng=seeded_rng(15))
    det = GroundDetector(cfg, CAMERA, seeded_rng(16))
    prior = dominant_plane_prior(det.points(frame.depth), cfg, seeded_rng(17))
    assert prior is not None
    res = det.detect(frame.depth, prior)
    assert res.status == ''
    assert res.height == pytest.approx(1.3, abs=0.01)
    assert res.pitch == pytest.approx(np.radians(20.0), abs=np.radians(0.5))
    assert res.roll == pytest.approx(np.radians(5.0), abs=np.radians(0.5))
