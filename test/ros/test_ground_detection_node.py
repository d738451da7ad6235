"""ground_detection node helpers without a master: depth decoding, the plane message, the overlay."""
import numpy as np
import pytest

from project4.perception.floor_plane import plane_from_height_pitch
from project4.perception.ground_detection import GroundResult
from project4.ros.camera_conversions import array_to_image
from project4.ros.ground_detection_node import PLANE_LAYOUT, depth_from_message, overlay, plane_message


def test_depth_from_16uc1_millimetres_and_kinect_disparity():
    mm = np.array([[0, 1500], [2500, 65535]], np.uint16)
    depth = depth_from_message(array_to_image(mm, '16UC1'), 'depth')
    assert np.isnan(depth[0, 0]) and depth[0, 1] == pytest.approx(1.5) and depth[1, 0] == pytest.approx(2.5)
    raw = np.array([[700, 2047]], np.uint16)
    kin = depth_from_message(array_to_image(raw, '16UC1'), 'kinect_disparity')
    assert kin[0, 0] == pytest.approx(1.03 / (3.31 - 0.00304 * 700), rel=1e-6) and np.isnan(kin[0, 1])
    with pytest.raises(ValueError):
        depth_from_message(array_to_image(np.zeros((2, 2), np.float32), '32FC1'), 'kinect_disparity')


def test_plane_message_layout():
    plane = plane_from_height_pitch(0.12, 0.26)
    res = GroundResult(np.zeros((2, 2), bool), plane, 0.12, 0.26, 0.0, 0.7, 4, '', None, None)
    msg = plane_message(res)
    assert msg.layout.dim[0].label.split(',') == list(PLANE_LAYOUT) and len(msg.data) == len(PLANE_LAYOUT)
    np.testing.assert_allclose(msg.data[:4], plane.coefficients())
    assert msg.data[4:] == pytest.approx([0.12, 0.26, 0.0, 0.7, 1.0])
    assert plane_message(res._replace(status='gate')).data[-1] == 0.0


def test_overlay_tints_only_the_ground():
    rgb = np.full((2, 3, 3), 100, np.uint8)
    mask = np.array([[True, False, False], [False, False, True]])
    out = overlay(rgb, mask)
    assert (out[~mask] == 100).all() and (out[mask] == [50, 177, 50]).all()
