"""ThrottledLog: one throttle per kind of message (no ROS master needed)."""
import pytest

from project4.ros.throttle import ThrottledLog


def test_each_key_has_its_own_throttle():
    now = [100.0]
    lines = []
    warn = ThrottledLog('node', 2.0, log=lines.append, clock=lambda: now[0])
    assert warn('no pose for 1.0 s', 'no_pose')
    assert warn('bad frame', 'frame')                       # another kind is not hidden by the first
    assert not warn('no pose for 1.5 s', 'no_pose')         # same kind, changed numbers: throttled
    now[0] += 1.9
    assert not warn('bad frame', 'frame')
    now[0] += 0.1
    assert warn('no pose for 3.5 s', 'no_pose') and warn('bad frame', 'frame')
    assert lines == ['node: no pose for 1.0 s', 'node: bad frame', 'node: no pose for 3.5 s', 'node: bad frame']


def test_default_key_is_the_text_and_period_validated():
    now = [0.0]
    lines = []
    warn = ThrottledLog('', 5.0, log=lines.append, clock=lambda: now[0])
    assert warn('a') and warn('b') and not warn('a')
    assert lines == ['a', 'b']
    with pytest.raises(ValueError, match='period'):
        ThrottledLog('x', float('nan'), log=print)
