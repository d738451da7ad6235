"""ESE650 set 20 reader on the real files (../shared/data/logs/ese650_set20), plus malformed inputs."""
import os

import numpy as np
import pytest
import scipy.io

from project4.datasets import ese650
from project4.datasets.errors import DatasetError
from data_paths import SHARED_DATA, missing_reason

DATA = os.path.join(SHARED_DATA, 'logs', 'ese650_set20')
needs_data = pytest.mark.skipif(not os.path.isdir(DATA), reason=missing_reason(DATA))


@needs_data
def test_encoders_counts_units_and_time():
    enc = ese650.load_encoders(os.path.join(DATA, 'Encoders20.mat'))
    assert enc.counts.shape == (4956, 4) and enc.t.shape == (4956,)
    assert enc.t[0] == 0.0 and np.all(np.diff(enc.t) > 0)
    assert 1.2e9 < enc.t0 < 1.4e9                          # Unix time, 2011
    assert np.median(np.diff(enc.t)) == pytest.approx(0.025, abs=0.002)   # ~40 Hz
    assert np.abs(enc.counts).max() <= 20                   # ticks per 25 ms interval, not cumulative
    ds_l, ds_r = ese650.wheel_travel(enc)
    assert ds_l.sum() == pytest.approx(96.5, abs=0.5)       # [m] of the whole run
    assert ds_r.sum() == pytest.approx(96.6, abs=0.5)
    assert np.max(np.abs(ds_l)) / np.median(np.diff(enc.t)) < 3.0     # below 3 m/s


@needs_data
def test_imu_units_and_shared_time_origin():
    enc, imu = ese650.load_set(DATA, 20)
    assert imu.acc.shape == (12187, 3) and imu.gyro.shape == (12187, 3)
    assert imu.t0 == enc.t0 and 0 < imu.t[0] < 1.0 and np.all(np.diff(imu.t) >= 0)
    assert np.median(np.diff(imu.t)) == pytest.approx(0.01, abs=0.001)   # ~100 Hz
    assert np.mean(imu.acc[:, 2]) == pytest.approx(1.0, abs=0.02)        # [g], z up
    assert np.abs(imu.gyro[:, 2]).max() < 3.0                           # [rad/s]


def test_malformed_files_raise_naming_the_field(tmp_path):
    bad = tmp_path / 'imu.mat'
    scipy.io.savemat(bad, {'vals': np.zeros((5, 3)), 'ts': np.zeros((1, 3))})
    with pytest.raises(DatasetError, match='vals'):
        ese650.load_imu(bad)
    back = tmp_path / 'imu2.mat'
    scipy.io.savemat(back, {'vals': np.zeros((6, 3)), 'ts': np.array([[1.0, 0.5, 2.0]])})
    with pytest.raises(DatasetError, match='backwards'):
        ese650.load_imu(back)
    with pytest.raises(DatasetError, match='Encoders'):
        ese650.load_encoders(back)


def test_wheel_travel_side_means_and_scale(tmp_path):
    path = tmp_path / 'enc.mat'
    counts = np.array([[360, 0], [0, 0], [360, 0], [0, 360]], dtype=np.int16)    # FR, FL, RR, RL
    scipy.io.savemat(path, {'Encoders': {'counts': counts, 'ts': np.array([[10.0, 10.025]])}})
    enc = ese650.load_encoders(path)
    ds_l, ds_r = ese650.wheel_travel(enc)
    circ = np.pi * ese650.WHEEL_DIAMETER
    np.testing.assert_allclose(ds_r, [circ, 0.0])
    np.testing.assert_allclose(ds_l, [0.0, circ / 2])
    np.testing.assert_allclose(enc.t, [0.0, 0.025])
