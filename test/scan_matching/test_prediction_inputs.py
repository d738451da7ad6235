"""IMU and wheel-odometry buffers give the motion between two scan times."""
import numpy as np

from project4.scan_matching.prediction_inputs import PoseBuffer, YawRateBuffer


def test_yaw_rate_integral():
    buf = YawRateBuffer()
    for t in np.arange(0.0, 1.0, 0.01):
        buf.add(t, 0.5 + 0.2 * t)
    # integral of 0.5 + 0.2 t over [0.2, 0.7]
    assert abs(buf.yaw_delta(0.2, 0.7) - (0.5 * 0.5 + 0.1 * (0.49 - 0.04))) < 1e-6
    assert buf.yaw_delta(0.5, 1.5) is None                    # not covered
    assert buf.add(0.99, float('nan')) == 'nan'
    assert buf.add(0.1, 0.0) == 'time_backwards'
    assert buf.yaw_delta(0.2, 0.7) is None                    # history was cleared


def test_pose_buffer_delta_in_the_first_pose_frame():
    buf = PoseBuffer()
    for t in np.arange(0.0, 1.0, 0.02):
        buf.add(t, (1.0 + t, 2.0, np.pi / 2))                 # driving along +x while facing +y
    d = buf.delta(0.1, 0.5)
    np.testing.assert_allclose(d, [0.0, -0.4, 0.0], atol=1e-9)  # seen from the base: to its right
    assert buf.delta(0.1, 3.0) is None
