"""A warning log throttled per kind of message (rospy.logwarn_throttle keys by calling line, not by message)."""
import time


class ThrottledLog:
    """Log each kind of message at most once per `period` [s] (wall clock, time.monotonic).

    warn = ThrottledLog('simulator', 5.0); warn(f'teleport to {x} refused', 'teleport'). The key names the
    kind of message (default: the text itself), so messages whose numbers change share one throttle when
    given one key, and different kinds never hide each other. log: the function that writes a line
    (default rospy.logwarn); clock: the time source [s] (for tests).
    """

    def __init__(self, prefix, period, log=None, clock=time.monotonic):
        if not period >= 0.0:
            raise ValueError(f'ThrottledLog period must be >= 0 s, got {period!r}')
        if log is None:
            import rospy
            log = rospy.logwarn
        self.prefix = prefix
        self.period = float(period)
        self.log = log
        self.clock = clock
        self._last = {}                              # key -> clock time it was last logged [s]

    def __call__(self, text, key=None):
        """Log `prefix: text` unless this key was logged less than `period` ago. Returns True if logged."""
        key = text if key is None else key
        now = self.clock()
        last = self._last.get(key)
        if last is not None and 0.0 <= now - last < self.period:   # a clock that went back: log again
            return False
        self._last[key] = now
        self.log(f'{self.prefix}: {text}' if self.prefix else text)
        return True
