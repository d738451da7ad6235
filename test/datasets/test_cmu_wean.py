"""The CMU Wean Hall reader: record counts, units (cm -> m), the laser offset, timestamps, map conversion."""
import gzip
import os

import numpy as np
import pytest

from project4.datasets.cmu_wean import (LASER_OFFSET, RANGE_MAX, read_wean_log, read_wean_map,
                                        read_wean_probabilities, read_wean_records, wean_to_occupancy)
from project4.datasets.laser_log import LogFormatError
from project4.geometry import compose
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs',
                    'cmu_wean')
needs_data = pytest.mark.skipif(not os.path.isdir(DATA), reason=missing_reason(DATA))


def _write_log(path, lines):
    with gzip.open(path, 'wt') as f:
        f.write('\n'.join(lines) + '\n')


def _laser_line(x, y, th, ranges_cm, ts):
    xl, yl = x + 25.0 * np.cos(th), y + 25.0 * np.sin(th)
    return 'L ' + ' '.join(f'{v:.6f}' for v in (x, y, th, xl, yl, th)) + ' ' + \
        ' '.join(str(int(r)) for r in ranges_cm) + f' {ts:.6f}'


def test_synthetic_log_units_and_fields(tmp_path):
    path = str(tmp_path / 'log.gz')
    ranges = np.arange(180) + 100
    _write_log(path, ['O 100.0 -200.0 0.5 0.010', _laser_line(100.0, -200.0, 0.5, ranges, 0.020),
                      'O 150.0 -200.0 0.6 0.080', _laser_line(150.0, -200.0, 0.6, ranges[::-1], 0.090)])
    rec = read_wean_records(path)
    np.testing.assert_allclose(rec['odom_poses'], [[1.0, -2.0, 0.5], [1.5, -2.0, 0.6]])
    np.testing.assert_allclose(rec['odom_times'], [0.01, 0.08])
    log = read_wean_log(path)
    assert len(log) == 2 and log.beam_count == 180
    np.testing.assert_allclose(log.times, [0.02, 0.09])
    np.testing.assert_allclose(log.ranges[0, :3], [1.00, 1.01, 1.02])
    np.testing.assert_allclose(log.odom_poses[1], [1.5, -2.0, 0.6])
    # beam 0 points to the robot's right, beam 90 ahead, counter-clockwise
    np.testing.assert_allclose(log.angles[[0, 90, 179]], np.radians([-90.0, 0.0, 89.0]))
    np.testing.assert_allclose(log.laser_pose, [LASER_OFFSET, 0.0, 0.0])
    assert log.travelled()[-1] == pytest.approx(0.5)


@pytest.mark.parametrize('line, message', [
    ('X 1 2 3 4', 'unknown record type'),
    ('O 1 2 3', 'has 4 numbers, got 3'),
    ('O 1 2 nan 4', 'non-finite'),
    ('O 1 2 a 4', 'line 1'),
])
def test_bad_lines_name_the_line(tmp_path, line, message):
    path = str(tmp_path / 'bad.gz')
    _write_log(path, [line, _laser_line(0, 0, 0, np.full(180, 100), 0.1)])
    with pytest.raises(LogFormatError, match=message):
        read_wean_log(path)


def test_time_going_backwards_is_an_error(tmp_path):
    path = str(tmp_path / 'back.gz')
    _write_log(path, [_laser_line(0, 0, 0, np.full(180, 100), 0.5), _laser_line(0, 0, 0, np.full(180, 100), 0.4)])
    with pytest.raises(LogFormatError, match='backwards'):
        read_wean_log(path)


def test_map_conversion_orientation_and_thresholds(tmp_path):
    # file row = x cell, column = y cell; v = P(free): 1 free, 0 wall, -1 unknown, 0.5 uncertain
    grid = np.array([[1.0, 0.0, -1.0], [0.5, 0.9, 0.1]])  # size_x 2, size_y 3
    path = str(tmp_path / 'map.dat')
    with open(path, 'w') as f:
        f.write('robot_specifications->global_mapsize_x  200\nrobot_specifications->global_mapsize_y  300\n'
                'robot_specifications->resolution 10\n\nglobal_map[0]: 2 3\n')
        for row in grid:
            f.write(' '.join(f'{v:.3f}' for v in row) + '\n')
    raw, res = read_wean_probabilities(path)
    assert res == pytest.approx(0.1)
    np.testing.assert_allclose(raw, grid)
    m = read_wean_map(path)
    assert (m.width, m.height) == (2, 3)
    # data[j, i] = cell (x = i, y = j)
    assert m.data[0, 0] == 0 and m.data[1, 0] == 100 and m.data[2, 0] == -1
    assert m.data[0, 1] == -1 and m.data[1, 1] == 0 and m.data[2, 1] == 100
    np.testing.assert_array_equal(wean_to_occupancy(grid), m.data)


def test_map_with_wrong_row_length(tmp_path):
    path = str(tmp_path / 'map.dat')
    with open(path, 'w') as f:
        f.write('global_map[0]: 2 3\n1 1 1\n1 1\n')
    with pytest.raises(LogFormatError, match='line 3: expected 3 values, got 2'):
        read_wean_map(path)


@needs_data
def test_real_logs_counts_units_and_laser_offset():
    counts = {1: 713, 2: 2251, 3: 1241, 4: 600}
    for n, expected in counts.items():
        rec = read_wean_records(os.path.join(DATA, f'robotdata{n}.log.gz'))
        assert rec['ranges'].shape == (expected, 180)
        # the laser pose is the robot pose moved 25 cm forward, in every record
        laser = compose(rec['robot_poses'], np.array([LASER_OFFSET, 0.0, 0.0]))
        np.testing.assert_allclose(laser[:, :2], rec['laser_poses'][:, :2], atol=1e-5)
        assert np.all(np.diff(rec['laser_times']) > 0) and rec['laser_times'][0] < 1.0
        # ranges in metres: a corridor is a few metres wide; no-return codes sit at RANGE_MAX or above
        r = rec['ranges']
        assert 0.3 < np.median(r) < 10.0 and r.max() >= RANGE_MAX - 1e-9
    log = read_wean_log(os.path.join(DATA, 'robotdata1.log.gz'))
    assert log.duration == pytest.approx(134.85, abs=0.01)
    assert 35.0 < log.travelled()[-1] < 45.0  # metres of odometry path


@needs_data
def test_real_map_shape_and_content():
    m = read_wean_map(os.path.join(DATA, 'wean.dat.gz'))
    assert (m.width, m.height, m.resolution) == (800, 800, pytest.approx(0.1))
    assert m.free.sum() > 30000 and m.occupied.sum() > 10000 and m.unknown.sum() > 400000
