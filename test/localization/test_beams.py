"""scan_problem: which LaserScans amcl must ignore (with a warning) rather than fail on."""
import numpy as np

from project4.localization.beams import scan_problem

HOKUYO = (-2.356194, 2.356194, 2 * 2.356194 / 1080)   # angle_min, angle_max, angle_increment [rad]


def test_a_well_formed_scan_is_usable():
    assert scan_problem(1081, *HOKUYO) is None
    assert scan_problem(1080, *HOKUYO) is None           # one reading short: rounding of the span, accepted
    assert scan_problem(5, 0.0, 0.0, 0.0) is None        # no increment: nothing to compare the count with


def test_empty_scan():
    assert 'empty' in scan_problem(0, *HOKUYO)


def test_non_finite_angles():
    lo, hi, inc = HOKUYO
    for angles in ((np.nan, hi, inc), (lo, np.inf, inc), (lo, hi, np.nan), (lo, hi, -np.inf)):
        assert 'not finite' in scan_problem(1081, *angles)


def test_range_count_that_the_angles_do_not_span():
    problem = scan_problem(100, *HOKUYO)
    assert '100 ranges' in problem and '1081 beams' in problem
