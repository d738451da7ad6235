"""Which scans the nodes skip by their stamp (project4.ros.scan_stamps)."""
from project4.ros.scan_stamps import FUTURE_TOLERANCE, OUT_OF_ORDER_SLACK, scan_stamp_problem


def test_scans_in_order_are_used_however_late_they_are_handled():
    assert scan_stamp_problem(10.0, 10.05) is None
    assert scan_stamp_problem(10.0, 10.05, previous=9.975) is None
    assert scan_stamp_problem(10.0, 13.0, previous=9.975) is None          # waited 3 s in a busy queue


def test_a_scan_from_the_future_is_skipped():
    assert 'future' in scan_stamp_problem(15.0, 10.0)
    assert scan_stamp_problem(10.0 + 0.9 * FUTURE_TOLERANCE, 10.0) is None


def test_an_older_scan_is_out_of_order_or_stray_unless_the_clock_went_back():
    assert 'out of order' in scan_stamp_problem(9.99, 10.0, previous=10.0)
    assert 'stray' in scan_stamp_problem(5.0, 10.0, previous=10.0)
    # a bag loop: the clock went back 10 s with the scans, so the scan reaches the node's reset
    assert scan_stamp_problem(0.5, 0.5, previous=10.0 + OUT_OF_ORDER_SLACK) is None
