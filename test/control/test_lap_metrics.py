"""Scoring helpers of tools/evaluate, and the tools' argument errors."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from project4.control.lap_metrics import count_laps, footprint_points, localization_errors, min_clearance
from project4.control.speed_profile import SpeedProfileConfig, lap_time
from project4.maps import OccupancyMap, distance_to_obstacles
from data_paths import COURSE_MAP

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')


def test_count_laps_needs_every_waypoint_in_order():
    t = np.linspace(0, 30, 3001)
    ang = 2 * np.pi * t / 10.0  # three laps of a circle of radius 5, 10 s each
    xy = np.column_stack([5 * np.cos(ang), 5 * np.sin(ang)])
    wps = np.array([[5, 0], [0, 5], [-5, 0], [0, -5], [5, 0]], float)
    ends, laps = count_laps(t, xy, wps, visit_radius=0.5)
    assert len(laps) == 3
    np.testing.assert_allclose(laps, 10.0, atol=0.2)  # a lap ends on entering visit_radius of the start
    # going back and forth near the start without going round is no lap
    wiggle = np.column_stack([5 * np.cos(0.3 * np.sin(t)), 5 * np.sin(0.3 * np.sin(t))])
    assert count_laps(t, wiggle, wps, visit_radius=0.5)[1] == []


def test_min_clearance_of_the_footprint():
    data = np.zeros((100, 100), np.int8)
    data[:, 60:] = 100  # wall from x = 3.0 m
    grid = OccupancyMap(data, 0.05, (0, 0, 0))
    dist = distance_to_obstacles(grid)
    pose = np.array([[2.0, 2.5, 0.0]])  # front edge at x = 2.4125
    assert min_clearance(grid, dist, pose) == pytest.approx(3.0 - 2.4125, abs=0.06)
    assert footprint_points(pose).shape == (1, 24, 2)


def test_localization_errors():
    t = np.linspace(0, 10, 101)
    truth = np.column_stack([t, np.zeros_like(t), np.zeros_like(t)])
    est_t = t[::10]
    est = truth[::10] + np.array([0.0, 0.1, np.radians(2.0)])
    rmse, emax, yaw = localization_errors(t, truth, est_t, est)
    assert rmse == pytest.approx(0.1)
    assert emax == pytest.approx(0.1)
    assert yaw == pytest.approx(2.0)


def test_lap_time_of_a_circle():
    ang = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    circle = np.column_stack([4 * np.cos(ang), 4 * np.sin(ang)])
    t, length = lap_time(circle, SpeedProfileConfig(v_max=10.0, a_lat_max=4.0))
    assert length == pytest.approx(2 * np.pi * 4, rel=1e-3)
    assert t == pytest.approx(length / 4.0, rel=0.01)  # v = sqrt(a r) = 4 m/s


@pytest.mark.parametrize('tool, args', [
    ('evaluate', ['--map', '/nonexistent.yaml']),
    ('evaluate', ['--map', COURSE_MAP, '--start', '1 2']),
    ('min_lap_time', ['--map', '/nonexistent.yaml']),
])
def test_tools_bad_arguments_exit_2(tool, args):
    run = subprocess.run([sys.executable, os.path.join(ROOT, 'tools', tool)] + args, capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip()


def test_gate_counts_a_waypoint_passed_wide():
    t = np.linspace(0, 10, 1001)
    ang = 2 * np.pi * t / 10.0
    xy = np.column_stack([5 * np.cos(ang), 5 * np.sin(ang)])
    wps = np.array([[5, 0], [0, 6.5], [-5, 0], [0, -5], [5, 0]], float)  # waypoint 1 is 1.5 m off the route
    assert len(count_laps(t, xy, wps, visit_radius=0.5)[1]) == 1
    assert count_laps(t, xy, wps, visit_radius=0.5, gate_half_width=1.0)[1] == []


def _evaluate_tool():
    from importlib.machinery import SourceFileLoader
    from importlib.util import module_from_spec, spec_from_loader
    loader = SourceFileLoader('evaluate_tool', os.path.join(ROOT, 'tools', 'evaluate'))
    module = module_from_spec(spec_from_loader('evaluate_tool', loader))
    loader.exec_module(module)
    return module


def test_a_run_whose_planning_failed_reports_no_lap():
    """slam_main finished with a planning error and the car never moved: no lap, not completed, the error."""
    import argparse
    import types
    tool = _evaluate_tool()
    start = np.array([-3.5, 12.0, 0.0])
    args = argparse.Namespace(map=COURSE_MAP, world=None, laps=1, max_speed=None, set=[], sync_topic='/odom')
    still = [[t, *start] for t in np.arange(0.0, 10.0, 0.05)]     # (t, x, y, yaw) standing at the start
    error = 'RRT failed from waypoint 9 to waypoint 10 after 4 attempts'
    rec = types.SimpleNamespace(truth=still, amcl=still, waypoints=None, path=None, collisions=0, drive=None,
                                result={'error': error, 'laps_completed': 0})
    report, _, _, _ = tool.score(args, start, rec, True, 10.0, 10.0)
    assert report['laps_completed'] == 0 and report['lap_times_s'] == [] and not report['completed']
    assert report['error'] == error and report['distance_m'] == 0.0


def test_count_laps_without_a_planned_loop_counts_none():
    t = np.linspace(0, 10, 101)
    xy = np.zeros((101, 2))
    assert count_laps(t, xy, np.zeros((0, 2))) == ([], [])
    assert count_laps(t, xy, np.zeros((2, 2))) == ([], [])          # start and end only: no loop


def test_min_lap_time_of_the_racing_line_beats_the_centre_line():
    """tools/min_lap_time at the car's limits: the minimum-curvature line slam_main drives is faster than the
    centre line (course: about 11.9 s against 14.7 s), and no lap beats length / v_max."""
    out = {}
    for line in ('centre', 'racing'):
        run = subprocess.run([sys.executable, os.path.join(ROOT, 'tools', 'min_lap_time'), '--map', COURSE_MAP,
                              '--line', line, '--json'], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        out[line] = json.loads(run.stdout)
        assert out[line]['min_lap_time_s'] >= out[line]['line_m'] / 5.0 - 1e-6
    assert out['racing']['min_lap_time_s'] < 0.9 * out['centre']['min_lap_time_s']
