"""static_transform_publisher's argument parsing (tf2_ros's two forms)."""
import math

import pytest

from project4.ros.static_tf_node import parse_args, ypr_to_quaternion


def test_yaw_pitch_roll_form():
    msg = parse_args(['0.265', '0', '0.075', '0', '0', '0', 'base_link', 'laser'])
    assert (msg.header.frame_id, msg.child_frame_id) == ('base_link', 'laser')
    t, r = msg.transform.translation, msg.transform.rotation
    assert (t.x, t.y, t.z) == (0.265, 0.0, 0.075)
    assert (r.x, r.y, r.z, r.w) == (0.0, 0.0, 0.0, 1.0)
    r = parse_args(['0', '0', '0', str(math.pi / 2), '0', '0', 'a', 'b']).transform.rotation
    assert (r.z, r.w) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5)))


def test_quaternion_form_is_normalised():
    r = parse_args(['1', '2', '3', '0', '0', '2', '2', 'a', 'b']).transform.rotation
    assert (r.x, r.y, r.z, r.w) == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))


def test_ypr_matches_composed_rotations():
    # Rz(yaw) Ry(pitch) Rx(roll): pure roll and pure pitch quaternions
    assert ypr_to_quaternion(0, 0, 0.4) == pytest.approx((math.sin(0.2), 0, 0, math.cos(0.2)))
    assert ypr_to_quaternion(0, 0.4, 0) == pytest.approx((0, math.sin(0.2), 0, math.cos(0.2)))


@pytest.mark.parametrize('argv', [[], ['0'] * 6 + ['a'], ['x', '0', '0', '0', '0', '0', 'a', 'b'],
                                  ['0', '0', '0', '0', '0', '0', 'a', 'a'], ['nan'] + ['0'] * 5 + ['a', 'b'],
                                  ['0'] * 7 + ['a', 'b']])
def test_bad_arguments_raise(argv):
    with pytest.raises(ValueError):
        parse_args(argv)
