"""Image / CameraInfo / transform conversions of the camera nodes (no ROS master)."""
import math

import numpy as np
import pytest

from project4.perception.pinhole import PinholeCamera, camera_link_to_base
from project4.ros.camera_conversions import (array_to_image, camera_from_info, camera_info, depth_image_metres,
                                             image_to_array, matrix_to_transform, transform_to_matrix)
from project4.testing import seeded_rng


@pytest.mark.parametrize('encoding, shape, dtype', [('32FC1', (4, 5), np.float32), ('16UC1', (4, 5), np.uint16),
                                                    ('mono8', (4, 5), np.uint8), ('rgb8', (4, 5, 3), np.uint8)])
def test_image_round_trip(encoding, shape, dtype):
    a = (seeded_rng(1).random(shape) * 200).astype(dtype)
    msg = array_to_image(a, encoding, frame_id='f')
    assert msg.step == shape[1] * a.itemsize * (shape[2] if len(shape) == 3 else 1)
    np.testing.assert_array_equal(image_to_array(msg), a)


def test_padded_rows_big_endian_and_bad_sizes():
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    msg = array_to_image(a, '32FC1')
    msg.data = b''.join(row.astype('>f4').tobytes() + b'\0' * 8 for row in a)
    msg.step, msg.is_bigendian = 24, 1
    np.testing.assert_array_equal(image_to_array(msg), a)
    msg.data = msg.data[:-30]
    with pytest.raises(ValueError, match='does not fit'):
        image_to_array(msg)
    msg.encoding = 'yuv422'
    with pytest.raises(ValueError, match='not supported'):
        image_to_array(msg)


def test_16uc1_depth_is_millimetres_and_zero_is_no_reading():
    msg = array_to_image(np.array([[0, 1500]], np.uint16), '16UC1')
    d = depth_image_metres(msg)
    assert np.isnan(d[0, 0]) and d[0, 1] == pytest.approx(1.5)


def test_camera_info_round_trip():
    cam = PinholeCamera.from_fov(320, 240, 1.5)
    assert camera_from_info(camera_info(cam, 'camera_optical')) == cam


def test_transform_round_trip():
    for pitch, yaw, roll in ((0.26, 0.0, 0.0), (1.2, -2.9, 0.4), (math.pi, 0.0, 0.0), (0.0, math.pi, math.pi)):
        t = camera_link_to_base(0.3, -0.1, 0.12, pitch, yaw, roll)
        back = transform_to_matrix(matrix_to_transform(t, 'a', 'b').transform)
        np.testing.assert_allclose(back, t, atol=1e-12)
