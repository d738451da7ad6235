"""ray_segment_ranges: exact distances to segments, inf on a miss, the nearest of several."""
import numpy as np

from project4.geometry import ray_segment_ranges


def test_ranges_inside_a_square_and_a_miss():
    square = np.array([[-1, -1, 1, -1], [1, -1, 1, 1], [1, 1, -1, 1], [-1, 1, -1, -1]], dtype=float)
    angles = np.array([0.0, np.pi / 2, np.pi, np.pi / 4])
    r = ray_segment_ranges((0.5, 0.0), angles, square)
    np.testing.assert_allclose(r, [0.5, 1.0, 1.5, np.hypot(0.5, 0.5)], atol=1e-12)
    wall = np.array([[2.0, -1.0, 2.0, 1.0]])
    assert np.isinf(ray_segment_ranges((0.0, 0.0), np.array([np.pi]), wall))[0]      # pointing away
    assert np.isinf(ray_segment_ranges((0.0, 0.0), np.array([np.pi / 3]), wall))[0]  # passes above its end
    near_far = np.array([[3.0, -1.0, 3.0, 1.0], [2.0, -1.0, 2.0, 1.0]])
    assert ray_segment_ranges((0.0, 0.0), np.array([0.0]), near_far)[0] == 2.0
