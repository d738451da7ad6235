"""Every log reader reports a missing or unreadable file as a DatasetError naming the file."""
import pytest

from project4.datasets import carmen, cmu_wean, ese650, killian, mines, rosbag2_scans
from project4.datasets.errors import DatasetError

READERS = {
    'carmen': carmen.load_carmen,
    'wean log': cmu_wean.read_wean_log,
    'wean map': cmu_wean.read_wean_map,
    'ese650 encoders': ese650.load_encoders,
    'ese650 imu': ese650.load_imu,
    'killian': killian.load_killian,
    'mines': mines.load_mines,
    'rosbag2': rosbag2_scans.read_rosbag2_laser_log,
}


@pytest.mark.parametrize('reader', READERS.values(), ids=READERS.keys())
def test_missing_file_is_a_dataset_error_naming_it(tmp_path, reader):
    path = tmp_path / 'absent.log'
    with pytest.raises(DatasetError, match='absent.log'):
        reader(str(path))


@pytest.mark.parametrize('content', [b'', b'MATLAB 5.0 MAT-file' + bytes(40), bytes(range(256)) * 4],
                         ids=['empty', 'truncated header', 'garbage'])
@pytest.mark.parametrize('reader', [ese650.load_encoders, ese650.load_imu])
def test_corrupt_mat_file_is_a_dataset_error(tmp_path, reader, content):
    path = tmp_path / 'broken.mat'
    path.write_bytes(content)
    with pytest.raises(DatasetError, match='broken.mat'):
        reader(str(path))


def test_a_folder_given_as_a_log_is_a_dataset_error(tmp_path):
    with pytest.raises(DatasetError, match='cannot read'):
        mines.load_mines(str(tmp_path))


TEXT_READERS = {k: v for k, v in READERS.items() if k in ('carmen', 'wean log', 'wean map', 'killian', 'mines')}


@pytest.mark.parametrize('reader', TEXT_READERS.values(), ids=TEXT_READERS.keys())
def test_binary_garbage_is_a_dataset_error(tmp_path, reader):
    path = tmp_path / 'garbage.log'
    path.write_bytes(bytes(range(128, 256)) * 8 + b'\n')
    with pytest.raises(DatasetError, match='garbage.log'):
        reader(str(path))


@pytest.mark.parametrize('reader', [carmen.load_carmen, cmu_wean.read_wean_log], ids=['carmen', 'wean log'])
def test_truncated_gzip_is_a_dataset_error(tmp_path, reader):
    import gzip
    whole = gzip.compress(b'# a comment line\n' * 2000)
    path = tmp_path / 'cut.log.gz'
    path.write_bytes(whole[:len(whole) // 2])
    with pytest.raises(DatasetError, match='cut.log.gz'):
        reader(str(path))
