"""Which scans a node skips by their stamp: stray scans from the future or from before the previous one.

A scan stamped more than FUTURE_TOLERANCE ahead of the ROS time now has no tf or odometry yet (a node waiting
for it stalls). A scan older than the previous one while the ROS clock did not go back is a stray one (a stale
copy, a second publisher), not time going backwards: only a clock that went back too (a bag looping) leads
to the node's reset. A scan older than the previous one by less than OUT_OF_ORDER_SLACK arrived out of order
and is skipped as well. Scans that waited in a busy node's queue stay usable however late they are handled.
"""
FUTURE_TOLERANCE = 1.0     # [s] a scan stamped further ahead of now is skipped
OUT_OF_ORDER_SLACK = 0.5   # [s] older than the previous scan by less than this: skipped (out of order)


def scan_stamp_problem(stamp, now, previous=None):
    """Why a scan stamped `stamp` [s] is skipped at ROS time `now` [s] after one stamped `previous` [s] (None:
    the first), or None when it is used (also when the clock went back with it: the caller resets)."""
    if stamp > now + FUTURE_TOLERANCE:
        return f'scan stamped {stamp - now:.2f} s in the future (beyond {FUTURE_TOLERANCE} s)'
    if previous is not None and stamp < previous:
        if stamp > previous - OUT_OF_ORDER_SLACK:
            return f'scan {previous - stamp:.3f} s older than the previous one (out of order)'
        if now >= previous:
            return (f'scan {previous - stamp:.2f} s older than the previous one while the clock did not go back '
                    '(a stray scan)')
    return None
