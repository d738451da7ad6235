"""Which scans the nodes skip by their stamp (project4.ros.scan_stamps)."""
from project4.ros.scan_stamps import OUT_OF_ORDER_SLACK, STAMP_TOLERANCE, scan_stamp_problem


def test_scans_near_now_and_in_order_are_used():
    assert scan_stamp_problem(10.0, 10.05) is None
    assert scan_stamp_problem(10.0, 10.05, previous=9.975) is None


def test_stray_stamps_far_from_now_are_skipped():
    assert 'future' in scan_stamp_problem(15.0, 10.0)
    assert 'past' in scan_stamp_problem(5.0, 10.0)
    assert scan_stamp_problem(10.0 + 0.9 * STAMP_TOLERANCE, 10.0) is None


def test_a_slightly_older_scan_is_out_of_order_and_a_much_older_one_is_time_going_back():
    assert 'out of order' in scan_stamp_problem(9.99, 10.0, previous=10.0)
    # a bag loop: the clock went back 10 s with the scans, so the scan is near now and reaches the reset
    assert scan_stamp_problem(0.5, 0.5, previous=10.0 + OUT_OF_ORDER_SLACK) is None
