"""Kinect v1 raw disparity -> depth and the RGB registration (the ESE650 formulas)."""
import numpy as np

from project4.perception.kinect import NO_READING, disparity_to_depth, register_color, rgb_pixel_of_ir


def test_disparity_to_depth_formula():
    d = np.array([[500, 700], [900, 1000]])
    np.testing.assert_allclose(disparity_to_depth(d), 1.03 / (-0.00304 * d + 3.31))
    assert disparity_to_depth(np.array([700]))[0] == np.float64(1.03 / (3.31 - 0.00304 * 700))


def test_no_reading_and_beyond_the_formula_are_nan():
    depth = disparity_to_depth(np.array([NO_READING, 1089, 1100, 600]))   # dd <= 0 from d >= 1088.8
    assert np.isnan(depth[:3]).all() and np.isfinite(depth[3])


def test_rgb_pixel_of_ir_formula():
    i, j, d = np.array([0.0, 320.0]), np.array([0.0, 240.0]), np.array([600, 800])
    dd = -0.00304 * d + 3.31
    i_rgb, j_rgb = rgb_pixel_of_ir(i, j, d)
    np.testing.assert_allclose(i_rgb, (526.37 * i - 7877.07 * dd + 19276) / 585.051)
    np.testing.assert_allclose(j_rgb, (526.37 * j + 16662) / 585.051)


def test_register_color_samples_the_registered_pixel():
    h, w = 48, 64
    rgb = np.zeros((480, 640, 3), np.uint8)
    rgb[..., 0] = np.arange(640) % 256          # red = column, green = row: a pixel tells where it came from
    rgb[..., 1] = (np.arange(480) % 256)[:, None]
    disparity = np.full((h, w), 700)
    disparity[0, 0] = NO_READING
    out = register_color(rgb, disparity)
    i_rgb, j_rgb = rgb_pixel_of_ir(10, 20, 700)
    assert out[20, 10, 0] == round(float(i_rgb)) % 256 and out[20, 10, 1] == round(float(j_rgb)) % 256
    assert (out[0, 0] == 0).all()
