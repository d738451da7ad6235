"""CARMEN corrected-log reader on a slice of the real Intel log, plus malformed input."""
import gzip
import os

import numpy as np
import pytest

from project4.datasets.carmen import beam_angles, load_carmen, match_scans, no_return_value
from project4.datasets.errors import DatasetError
from project4.geometry import relative
from data_paths import SHARED_DATA, missing_reason
from project4.testing import seeded_rng

DATA = os.path.join(SHARED_DATA, 'logs', 'carmen',
                    'intel-corrected.log.gz')
needs_data = pytest.mark.skipif(not os.path.isfile(DATA), reason=missing_reason(DATA))


@needs_data
def test_intel_slice_shapes_poses_and_odometry():
    c = load_carmen(DATA, max_scans=50)
    log = c.log
    assert len(log) == 50 and log.beam_count == 180
    assert log.angle_increment == pytest.approx(np.pi / 180) and log.angle_min == pytest.approx(-np.pi / 2 + np.pi / 360)
    np.testing.assert_allclose(c.reference[0], [0.600266, -0.0320327, -0.354665])   # first FLASER pose
    assert log.times[0] == pytest.approx(32.9068)
    np.testing.assert_allclose(log.odom_poses[0], c.reference[0])
    # the 2nd scan's odometry increment: last ODOM before it relative to the first FLASER pose
    inc = relative(log.odom_poses[0], log.odom_poses[1])
    np.testing.assert_allclose(inc, relative(c.reference[0], [0.60258, -0.034798, -0.920053]), atol=1e-9)
    assert np.all(np.diff(log.times) >= 0) and np.max(log.ranges[np.isfinite(log.ranges)]) < 81.83
    assert np.any(np.isinf(log.ranges))                     # the SICK's 81.83 m "no return" readings


def test_malformed_lines_name_the_file_and_line(tmp_path):
    bad = tmp_path / 'bad.log'
    bad.write_text('# comment\nODOM 0 0 0 0 0 0 1.0 host 1.0\nFLASER 3 1.0 2.0\n')
    with pytest.raises(DatasetError, match='bad.log:3'):
        load_carmen(bad)
    empty = tmp_path / 'empty.log.gz'
    with gzip.open(empty, 'wt') as f:
        f.write('ODOM 0 0 0 0 0 0 1.0 host 1.0\n')
    with pytest.raises(DatasetError, match='no FLASER'):
        load_carmen(empty)
    with pytest.raises(DatasetError, match='cannot read'):
        load_carmen(tmp_path / 'missing.log')


@needs_data
def test_intel_stamps_that_go_back_take_the_latest_earlier_stamp():
    c = load_carmen(DATA)
    assert c.held_stamps == 4 and np.all(np.diff(c.log.times) >= 0)
    assert c.log.times[295] == pytest.approx(940.654)      # stamped 940.54, after a scan stamped 940.654


def test_stamps_jumping_back_beyond_jitter_are_an_error(tmp_path):
    def log_with_stamps(stamps):
        lines = [f'FLASER 2 1.0 2.0 0 0 0 0 0 0 {t} h {t}' for t in stamps]
        path = tmp_path / 'jump.log'
        path.write_text('\n'.join(lines) + '\n')
        return path

    held = load_carmen(log_with_stamps([1.0, 2.0, 1.5, 3.0]))
    np.testing.assert_array_equal(held.log.times, [1.0, 2.0, 2.0, 3.0])
    assert held.held_stamps == 1
    with pytest.raises(DatasetError, match='jump.log:3: .*1.500 s before'):
        load_carmen(log_with_stamps([1.0, 2.0, 0.5, 3.0]))
    assert load_carmen(log_with_stamps([1.0, 2.0, 0.5, 3.0]), max_time_back=2.0).held_stamps == 1
    with pytest.raises(ValueError, match='max_time_back'):
        load_carmen(log_with_stamps([1.0, 2.0]), max_time_back=np.nan)


def test_beam_angles_for_odd_and_even_counts():
    assert beam_angles(181) == pytest.approx((-np.pi / 2, np.pi / 180))
    a0, inc = beam_angles(360)
    assert a0 + 359 * inc == pytest.approx(np.pi / 2 - np.pi / 720)


def _write_log(path, scans):
    lines = []
    for k, r in enumerate(scans):
        lines.append(f'FLASER {len(r)} ' + ' '.join(f'{v:g}' for v in r) + f' {k} 0 0 {k} 0 0 {k} h {k}')
    path.write_text('\n'.join(lines) + '\n')
    return path


def test_no_return_readings_are_invalid_not_walls(tmp_path):
    # a logger that clipped "no return" at 50 m (as aces), and one with the SICK's 81.83 / 81.91 codes
    clipped = load_carmen(_write_log(tmp_path / 'clip.log', [[3.0, 50.0, 43.8], [50.0, 4.0, 5.0]])).log
    assert np.isinf(clipped.ranges[0, 1]) and np.isinf(clipped.ranges[1, 0])
    assert clipped.ranges[0, 2] == 43.8 and clipped.ranges[0, 0] == 3.0
    sick = load_carmen(_write_log(tmp_path / 'sick.log', [[81.91, 2.0, 50.0], [81.83, 4.0, 5.0]])).log
    np.testing.assert_array_equal(sick.ranges, [[np.inf, 2.0, 50.0], [np.inf, 4.0, 5.0]])
    # short logs without a clip value keep every reading; an explicit value overrides the detection
    plain = load_carmen(_write_log(tmp_path / 'plain.log', [[2.0, 2.0, 1.0]])).log
    np.testing.assert_array_equal(plain.ranges, [[2.0, 2.0, 1.0]])
    assert no_return_value([[30.0, 30.0, 1.0]]) == 30.0 and no_return_value([[30.0, 29.0]]) == np.inf
    forced = load_carmen(tmp_path / 'plain.log', no_return=1.5).log
    np.testing.assert_array_equal(forced.ranges, [[np.inf, np.inf, 1.0]])


def test_match_scans_finds_a_subset_in_nearly_the_same_order():
    raw = seeded_rng(6).uniform(0.5, 20.0, (300, 30))
    raw[:, 3] = np.inf
    pick = np.array([2, 40, 39, 120, 121, 299])             # 40 before 39: stamps that went back
    np.testing.assert_array_equal(match_scans(raw[pick] + 1e-5, raw), pick)
    with pytest.raises(DatasetError, match='scan 1 equals no raw scan'):
        match_scans(np.vstack([raw[2], raw[3] + 0.01]), raw)
