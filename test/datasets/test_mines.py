"""Paris Mines exp1.dat reader on a short slice of the real file, plus malformed lines."""
import os

import numpy as np
import pytest

from project4.datasets import mines
from project4.datasets.errors import DatasetError
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs', 'mines', 'exp1.dat')
needs_data = pytest.mark.skipif(not os.path.isfile(DATA), reason=missing_reason(DATA))


@needs_data
def test_slice_counts_units_and_time():
    log = mines.load_mines(DATA, max_scans=100)
    assert log.t.shape == (100,) and log.ticks.shape == (100, 2) and log.ranges.shape == (100, 682)
    assert log.t[0] == 0.0 and np.all(np.diff(log.t) > 0)
    assert log.t0 == pytest.approx(212.387282)
    assert np.median(np.diff(log.t)) == pytest.approx(0.1, abs=0.01)      # 10 Hz scans
    np.testing.assert_array_equal(log.ticks[0], [29221, 25178])
    steps = np.diff(log.ticks, axis=0)
    assert np.all(np.abs(steps) < 1000) and np.all(steps.sum(axis=0) > 20000)   # cumulative, mostly forwards
    valid = log.ranges[np.isfinite(log.ranges)]
    assert valid.min() >= 0.001 and valid.max() <= mines.RANGE_MAX
    assert log.ranges[0, 0] != log.ranges[0, 0]                           # 0 mm -> NaN
    assert log.ranges[0, 174] == pytest.approx(2.229)                     # [m], token 24 + 174


@needs_data
def test_whole_log_travel():
    log = mines.load_mines(DATA)
    assert log.t.size == 756 and log.t[-1] == pytest.approx(74.62, abs=0.01)
    ds_l, ds_r = mines.wheel_travel(log)
    assert ds_l.size == 755
    assert ds_l.sum() == pytest.approx(44.16, abs=0.05) and ds_r.sum() == pytest.approx(44.78, abs=0.05)


def test_angles_span_240_degrees_counter_clockwise():
    a = mines.scan_angles()
    assert a.size == 682 and a[0] == pytest.approx(-np.radians(120)) and a[-1] == pytest.approx(np.radians(120))
    assert np.all(np.diff(a) > 0)


def test_malformed_lines(tmp_path):
    short = tmp_path / 'short.dat'
    short.write_text('1 2 3 4\n')
    with pytest.raises(DatasetError, match='short.dat:1'):
        mines.load_mines(short)
    line = ' '.join(['5'] * 706) + ' \n'
    back = tmp_path / 'back.dat'
    back.write_text('1000 ' + line[2:] + '500 ' + line[2:])
    with pytest.raises(DatasetError, match='back.dat:2'):
        mines.load_mines(back)
    text = tmp_path / 'text.dat'
    text.write_text('1000 0 x ' + ' '.join(['5'] * 704) + '\n')
    with pytest.raises(DatasetError, match='text.dat:1'):
        mines.load_mines(text)
