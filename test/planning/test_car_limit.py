"""Tracks tighter than the course's RRT arc: the plan falls back to the car's own steering limit, and only a
truly undrivable track (a gap narrower than the car needs) is refused, the error naming the place."""
import re

import numpy as np
import pytest

from project4.control.mission import MainConfig
from project4.planning.circuit import plan_circuit
from project4.planning.polyline import closed_curvature
from project4.planning.waypoints import WaypointError
from project4.testing import seeded_rng

from planning_helpers import stadium_track

CFG = MainConfig()


def _plan(rot, start, fallback):
    return plan_circuit(rot, start, CFG.waypoint_config(), CFG.rrt_config(), CFG.smoothing_config(),
                        rng=seeded_rng(0), fallback_alpha=CFG.car_alpha if fallback else None)


def test_a_hairpin_tighter_than_the_course_arc_is_planned_within_the_cars_limit():
    # centre-line radius 1.1 m, corridor 1.2 m: the widest turn keeping 0.4 m clearance has a radius of
    # 1.3 m (0.77 1/m), sharper than the course's tan(0.2) / 0.325 = 0.62 1/m, within the car's
    # tan(0.34 - 0.05) / 0.325 = 0.92 1/m
    rot, _, start = stadium_track(radius=1.1, width=1.2)
    assert CFG.kappa_limit < 0.77 < CFG.car_kappa_limit < np.tan(CFG.max_steering) / CFG.wheelbase
    c = _plan(rot, start, fallback=True)
    assert c.fallback and c.max_alpha == pytest.approx(CFG.car_alpha)      # the course limit gave no loop
    assert c.kappa_limit == pytest.approx(CFG.car_kappa_limit)
    kappa = np.abs(closed_curvature(c.path)[0])
    assert CFG.kappa_limit < kappa.max() <= CFG.car_kappa_limit
    assert not c.tree.blocked(c.path).any()                                # the RRT's margin
    assert c.clearance.min() >= CFG.margin * rot.res
    # the speed profile slows the car for that curvature: v <= sqrt(a_lat_max / kappa) (no faster than
    # 2.2 m/s in the hairpins, on the 0.92 1/m limit)
    from project4.control.pure_pursuit import PurePursuit
    speeds = PurePursuit(c.path, CFG.pursuit_config(), CFG.speed_config()).speeds
    assert np.all(speeds <= np.sqrt(CFG.a_lat_max / np.maximum(kappa, 1e-9)) + 1e-9)
    assert speeds.min() < np.sqrt(CFG.a_lat_max / CFG.kappa_limit)


def test_a_gap_narrower_than_the_car_needs_is_refused_naming_the_place():
    rot, _, start = stadium_track(radius=1.6, width=1.2, gap=0.5)          # the bump stands at x in +-0.4 m
    with pytest.raises(WaypointError) as err:
        _plan(rot, start, fallback=True)
    message = str(err.value)
    found = re.search(r'narrowest gap of the circuit, ([0-9.]+) m at \(([-0-9.]+), ([-0-9.]+)\)', message)
    assert found, message
    gap, x, y = (float(v) for v in found.groups())
    assert gap == pytest.approx(0.5, abs=0.06)
    assert abs(x) <= 0.45 and y < 0                                        # at the bump, on the lower straight
    assert '0.60 m the car needs' in message
