"""Which scans a node skips by their stamp: stray scans stamped far from now, or slightly out of order.

A scan stamped more than STAMP_TOLERANCE from the ROS time now was not taken now: a scan stamped in the
future has no tf or odometry yet (a node waiting for it stalls), and one from seconds ago (a stray publisher,
a stale copy) would look like time going backwards and reset the odometry. Time really going backwards (a
bag looping) moves the ROS clock back too, so its scans stay close to now and still reach the reset. A scan
older than the previous one by less than OUT_OF_ORDER_SLACK arrived out of order and is skipped too.
"""
STAMP_TOLERANCE = 1.0      # [s] |stamp - now| beyond this: skipped
OUT_OF_ORDER_SLACK = 0.5   # [s] older than the previous scan by less than this: skipped (more: time went back)


def scan_stamp_problem(stamp, now, previous=None):
    """Why a scan stamped `stamp` [s] is skipped at ROS time `now` [s] after one stamped `previous` [s] (None:
    the first), or None when it is used."""
    if stamp > now + STAMP_TOLERANCE:
        return f'scan stamped {stamp - now:.2f} s in the future (beyond {STAMP_TOLERANCE} s)'
    if stamp < now - STAMP_TOLERANCE:
        return f'scan stamped {now - stamp:.2f} s in the past (beyond {STAMP_TOLERANCE} s)'
    if previous is not None and previous - OUT_OF_ORDER_SLACK < stamp < previous:
        return f'scan {previous - stamp:.3f} s older than the previous one (out of order)'
    return None
