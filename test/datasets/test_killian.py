"""MIT Killian Court g2o reader: counts, units and odometry on the real file, plus malformed input."""
import os
import zipfile

import numpy as np
import pytest

from project4.datasets.errors import DatasetError
from project4.datasets.killian import load_killian
from project4.geometry import relative
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs',
                    'mit_killian', 'killian.g2o.zip')
needs_data = pytest.mark.skipif(not os.path.isfile(DATA), reason=missing_reason(DATA))


def _scan(ranges, x=0.0, y=0.0, th=0.0, stamp=1.0):
    pose = f'{x} {y} {th}'
    return (f'ROBOTLASER1 0 -1.570796 3.141593 0.017453 50.0 0.1 0 {len(ranges)} '
            + ' '.join(str(r) for r in ranges) + f' 0 {pose} {pose} 0 0 0 0 0 {stamp} host {stamp}')


@needs_data
def test_whole_file_counts_units_and_reference():
    k = load_killian(DATA)
    log = k.log
    assert len(log) == 3873 and log.beam_count == 180 and k.loops.shape == (1115, 2)
    assert log.angle_min == pytest.approx(-np.pi / 2) and log.angle_increment == pytest.approx(np.radians(1), abs=1e-6)
    assert log.range_max == 50.0
    assert np.nanmin(log.ranges) > 0.2 and np.median(log.ranges) < 50.0   # metres, not cm or mm
    np.testing.assert_allclose(k.reference[0], [1.96, 37.867, -2.01239])
    np.testing.assert_allclose(k.reference[-1], [4.870918, 38.319812, -1.424041])
    assert log.times[0] == pytest.approx(1031745824.658) and log.duration == pytest.approx(7672.69, abs=0.01)
    assert 1850 < log.travelled()[-1] < 1950                                # ~1.9 km around Killian Court
    assert np.all((k.loops >= 0) & (k.loops < len(log)))
    # odometry = chained sequential edges: its first increment is edge 0 -> 1, which the reference is not
    np.testing.assert_allclose(relative(log.odom_poses[0], log.odom_poses[1]), [0.569450, 0.000409, 0.005789],
                               atol=1e-9)
    np.testing.assert_allclose(log.odom_poses[0], k.reference[0])
    steps = np.hypot(*np.diff(log.odom_poses[:, :2], axis=0).T)
    assert np.median(steps) == pytest.approx(0.5, abs=0.1)                  # one scan per ~0.5 m
    assert 1.0 < np.hypot(*(log.odom_poses[-1, :2] - k.reference[-1, :2])) < 200.0  # odometry drifts


@needs_data
def test_max_scans_keeps_a_prefix_and_its_loops():
    k = load_killian(DATA, max_scans=40)
    assert len(k.log) == 40 and k.reference.shape == (40, 3)
    assert k.loops.shape[1] == 2 and np.all(k.loops < 40)


def test_plain_g2o_and_zip_parse_alike(tmp_path):
    text = '\n'.join([
        'VERTEX_SE2 0 1.0 2.0 0.0', _scan([1.0, 2.0, 60.0], 1.0, 2.0, 0.0, 10.0),
        'VERTEX_SE2 1 1.5 2.0 0.1', _scan([1.5, 2.5, 3.0], 1.5, 2.0, 0.1, 10.5),
        '#SEQUENTIAL EDGES', 'EDGE_SE2 0 1 0.4 0.0 0.1 500 0 0 500 0 5000',
        '#LOOP EDGES', 'EDGE_SE2 1 0 -0.5 0 -0.1 500 0 0 500 0 5000', ''])
    g2o = tmp_path / 'killian.g2o'
    g2o.write_text(text)
    zipped = tmp_path / 'k.zip'
    with zipfile.ZipFile(zipped, 'w') as z:
        z.writestr('__MACOSX/._killian.g2o', 'junk')
        z.writestr('killian.g2o', text)
    for path in (g2o, zipped):
        k = load_killian(path)
        np.testing.assert_allclose(k.log.odom_poses, [[1.0, 2.0, 0.0], [1.4, 2.0, 0.1]])
        np.testing.assert_allclose(k.reference[1], [1.5, 2.0, 0.1])
        np.testing.assert_array_equal(k.loops, [[1, 0]])
        assert k.log.valid_mask()[0].tolist() == [True, True, False]        # 60 m >= max_range 50: no return


def test_malformed_input_names_the_file_and_line(tmp_path):
    bad = tmp_path / 'bad.g2o'
    bad.write_text('VERTEX_SE2 0 1.0 2.0 0.0\nROBOTLASER1 0 -1.57 3.14 0.0174 50 0.1 0 3 1.0 2.0\n')
    with pytest.raises(DatasetError, match='bad.g2o:2'):
        load_killian(bad)
    nolaser = tmp_path / 'nolaser.g2o'
    nolaser.write_text('VERTEX_SE2 0 1.0 2.0 0.0\nVERTEX_SE2 1 1.0 2.0 0.0\n')
    with pytest.raises(DatasetError, match='no ROBOTLASER1'):
        load_killian(nolaser)
    noedge = tmp_path / 'noedge.g2o'
    noedge.write_text('\n'.join(['VERTEX_SE2 0 0 0 0', _scan([1.0]), 'VERTEX_SE2 1 0 0 0', _scan([1.0], stamp=2.0)]))
    with pytest.raises(DatasetError, match='no sequential edge from vertex 0'):
        load_killian(noedge)
    with pytest.raises(DatasetError, match='cannot read'):
        load_killian(tmp_path / 'missing.g2o')
    with pytest.raises(DatasetError, match='no killian.g2o'):
        emptyzip = tmp_path / 'e.zip'
        with zipfile.ZipFile(emptyzip, 'w') as z:
            z.writestr('other.txt', 'x')
        load_killian(emptyzip)
