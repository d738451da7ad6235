"""map_server's file format: hand-computed cells on small maps built in tmp_path, the course map, bad input."""
import os

import cv2
import numpy as np
import pytest
import yaml

from project4.maps import MapError, OccupancyMap, load_map, save_map
from project4.maps import map_io
from data_paths import SHARED_DATA, missing_reason

COURSE = os.path.join(SHARED_DATA, 'course')
COURSE_YAML = os.path.join(COURSE, 'mymap.yaml')


def write_pgm(path, pixels):
    """A binary PGM written by hand (no image library), rows top to bottom."""
    pixels = np.asarray(pixels, dtype=np.uint8)
    with open(path, 'wb') as f:
        f.write(f'P5\n{pixels.shape[1]} {pixels.shape[0]}\n255\n'.encode('ascii'))
        f.write(pixels.tobytes())


def write_yaml(path, image='m.pgm', resolution=0.5, origin=(0.0, 0.0, 0.0), negate=0, occupied_thresh=0.65,
               free_thresh=0.196, mode=None, drop=(), raw_lines=()):
    fields = {'image': image, 'resolution': resolution, 'origin': list(origin), 'negate': negate,
              'occupied_thresh': occupied_thresh, 'free_thresh': free_thresh}
    if mode is not None:
        fields['mode'] = mode
    lines = [f'{k}: {v}' for k, v in fields.items() if k not in drop] + list(raw_lines)
    path.write_text('\n'.join(lines) + '\n')
    return path


def make_map(tmp_path, pixels, **yaml_fields):
    write_pgm(tmp_path / 'm.pgm', pixels)
    return load_map(write_yaml(tmp_path / 'm.yaml', **yaml_fields))


def test_row_zero_of_the_image_is_the_top_of_the_map(tmp_path):
    m = make_map(tmp_path, [[0, 254, 205],
                            [254, 254, 0]])
    assert m.width == 3 and m.height == 2
    # data row 0 is the bottom of the map = the last image row
    np.testing.assert_array_equal(m.data, [[0, 0, 100],
                                           [100, 0, -1]])


def test_negate_swaps_black_and_white(tmp_path):
    # negate: v -> 255 - v, so 0 -> 255 (occ 0, free); 254 -> 1 (occ 254/255, occupied);
    # 205 -> 50 (occ 205/255 = 0.80, occupied); 230 -> 25 (occ 0.90, occupied); 30 -> 225 (occ 0.118, free)
    m = make_map(tmp_path, [[0, 254, 205, 230, 30]], negate=1)
    np.testing.assert_array_equal(m.data, [[0, 100, 100, 100, 0]])


def test_thresholds_are_strict_inequalities(tmp_path):
    # occ = (255 - v) / 255 with occupied_thresh 0.6 (v = 102 exactly) and free_thresh 0.2 (v = 204 exactly):
    # 101 -> 0.604 occupied, 102 -> 0.6 (not above) unknown, 103 -> 0.596 unknown,
    # 203 -> 0.204 unknown, 204 -> 0.2 (not below) unknown, 205 -> 0.196 free
    m = make_map(tmp_path, [[101, 102, 103, 203, 204, 205]], occupied_thresh=0.6, free_thresh=0.2)
    np.testing.assert_array_equal(m.data, [[100, -1, -1, -1, -1, 0]])


def test_map_saver_unknown_grey_stays_unknown_with_default_thresholds(tmp_path):
    # 205 -> occ 50/255 = 0.19608 > 0.196: unknown, as map_saver intends; 206 -> 0.1922 free
    m = make_map(tmp_path, [[205, 206, 254, 0]])
    np.testing.assert_array_equal(m.data, [[-1, 0, 0, 100]])


def test_scale_mode(tmp_path):
    # free 0.2, occupied 0.6: value = int(1 + 98 (occ - 0.2) / 0.4) between the thresholds
    # 150 -> occ 0.41176, ratio 0.52941 -> 52.88 -> 52; 102 -> occ 0.6, ratio 1 -> 99; 204 -> ratio 0 -> 1
    m = make_map(tmp_path, [[0, 255, 150, 102, 204]], occupied_thresh=0.6, free_thresh=0.2, mode='scale')
    np.testing.assert_array_equal(m.data, [[100, 0, 52, 99, 1]])


def test_raw_mode_keeps_pixel_values(tmp_path):
    m = make_map(tmp_path, [[0, 100, 101, 255]], mode='raw')
    np.testing.assert_array_equal(m.data, [[0, 100, 101, -1]])  # 255 wraps to -1 like map_server's int8
    m = make_map(tmp_path, [[0, 100, 155, 255]], mode='raw', negate=1)
    np.testing.assert_array_equal(m.data, [[-1, -101, 100, 0]])


def test_trinary_mode_is_the_default_and_named_mode_accepted(tmp_path):
    a = make_map(tmp_path, [[0, 128, 254]])
    b = make_map(tmp_path, [[0, 128, 254]], mode='trinary')
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.data, [[100, -1, 0]])


def test_colour_png_averages_channels(tmp_path):
    # BGR pixels: mean 170 -> occ 0.333 unknown; mean 20 -> occupied; mean 250 -> free
    img = np.array([[[0, 255, 255], [60, 0, 0], [250, 250, 250]]], dtype=np.uint8)
    assert cv2.imwrite(str(tmp_path / 'c.png'), img)
    m = load_map(write_yaml(tmp_path / 'c.yaml', image='c.png'))
    np.testing.assert_array_equal(m.data, [[-1, 100, 0]])


def test_png_with_alpha(tmp_path):
    # BGRA pixels. map_server averages alpha in with the colour in trinary mode; in scale mode it
    # averages the colour only and makes an in-between value with alpha 0 unknown.
    img = np.array([[[254, 254, 254, 0],      # trinary: mean 190.5, occ 0.253 -> -1 | scale: occ 1/255 -> 0
                     [0, 0, 0, 255],          # trinary: mean 63.75, occ 0.75 -> 100 | scale: occ 1 -> 100
                     [100, 100, 100, 255],    # trinary: mean 138.75, occ 0.456 -> -1 | scale: occ 0.6078 -> 89
                     [100, 100, 100, 0],      # trinary: mean 75, occ 0.706 -> 100   | scale: alpha 0 -> -1
                     [255, 255, 255, 255]]],  # free in both
                   dtype=np.uint8)
    assert cv2.imwrite(str(tmp_path / 'a.png'), img)
    trinary = load_map(write_yaml(tmp_path / 'a.yaml', image='a.png'))
    np.testing.assert_array_equal(trinary.data, [[-1, 100, -1, 100, 0]])
    # scale: 1 + 98 * (155/255 - 0.196) / (0.65 - 0.196) = 89.9 -> 89
    scale = load_map(write_yaml(tmp_path / 'a.yaml', image='a.png', mode='scale'))
    np.testing.assert_array_equal(scale.data, [[0, 100, 89, -1, 0]])


def test_origin_with_yaw_and_cell_geometry(tmp_path):
    m = make_map(tmp_path, np.full((2, 4), 254), resolution=0.5, origin=(1.0, 2.0, np.pi / 2))
    assert m.origin == pytest.approx((1.0, 2.0, np.pi / 2))
    # cell (0, 0): local centre (0.25, 0.25) rotated by 90 deg -> (-0.25, 0.25) -> world (0.75, 2.25)
    np.testing.assert_allclose(m.cell_to_world(0, 0), (0.75, 2.25), atol=1e-12)
    # cell (3, 1): local (1.75, 0.75) -> (-0.75, 1.75) -> world (0.25, 3.75)
    np.testing.assert_allclose(m.cell_to_world(3, 1), (0.25, 3.75), atol=1e-12)
    i, j = m.world_to_cell(np.array([0.25, 0.75, 0.9]), np.array([3.75, 2.25, 2.1]))
    np.testing.assert_array_equal(i, [3, 0, 0])
    np.testing.assert_array_equal(j, [1, 0, 0])
    # a point behind the origin (world x > 1 is local y < 0) lies outside the grid
    i, j = m.world_to_cell(1.1, 2.1)
    assert not m.contains(i, j)


def test_image_path_relative_to_yaml_and_absolute(tmp_path):
    sub = tmp_path / 'images'
    sub.mkdir()
    write_pgm(sub / 'x.pgm', [[0]])
    assert load_map(write_yaml(tmp_path / 'rel.yaml', image='images/x.pgm')).data[0, 0] == 100
    other = tmp_path / 'elsewhere'
    other.mkdir()
    assert load_map(write_yaml(other / 'abs.yaml', image=str(sub / 'x.pgm'))).data[0, 0] == 100


# ---------------------------------------------------------------- the course's SLAM map

@pytest.fixture(scope='module')
def course_map():
    if not os.path.isfile(COURSE_YAML):
        pytest.skip(missing_reason(COURSE_YAML))
    return load_map(COURSE_YAML)


def test_course_map_size_and_extent(course_map):
    assert (course_map.width, course_map.height) == (179, 540)
    assert course_map.resolution == pytest.approx(0.05)
    np.testing.assert_allclose(course_map.extent(), (-4.5, 4.45, -13.5, 13.5), atol=1e-9)


def test_course_map_known_cells(course_map):
    img = cv2.imread(os.path.join(COURSE, 'slam_map.pgm'), cv2.IMREAD_UNCHANGED)
    # image (row r, col c) is cell (i = c, j = 539 - r); 250 free, 85 island, dark walls
    for r, c in [(0, 0), (269, 90), (269, 20), (100, 160), (539, 178), (515, 95)]:
        expected = 100 if img[r, c] < 90 else (0 if img[r, c] > 205 else None)
        assert course_map.data[539 - r, c] == expected, (r, c, img[r, c])
    # world points: the start is free, the island centre is occupied, the free box is occupied
    for (x, y), value in [((-3.5, 12.0), 0), ((0.0, 0.0), 100), ((0.28, -12.2), 100), ((3.5, -5.0), 0)]:
        i, j = course_map.world_to_cell(x, y)
        assert course_map.data[j, i] == value, (x, y)


# ---------------------------------------------------------------- bad input

def good_files(tmp_path):
    write_pgm(tmp_path / 'm.pgm', [[0, 254]])
    return write_yaml(tmp_path / 'm.yaml')


def assert_map_error(path, *words):
    with pytest.raises(MapError) as err:
        load_map(path)
    message = str(err.value)
    assert '\n' not in message
    for word in words:
        assert str(word) in message, (word, message)


def test_missing_yaml(tmp_path):
    assert_map_error(tmp_path / 'nope.yaml', 'nope.yaml', 'not found')


def test_yaml_that_is_not_a_mapping(tmp_path):
    (tmp_path / 'list.yaml').write_text('- 1\n- 2\n')
    assert_map_error(tmp_path / 'list.yaml', 'list.yaml', 'mapping')


def test_yaml_syntax_error(tmp_path):
    (tmp_path / 'bad.yaml').write_text('image: [unclosed\n')
    assert_map_error(tmp_path / 'bad.yaml', 'bad.yaml')


def test_missing_image(tmp_path):
    write_yaml(tmp_path / 'm.yaml', image='gone.pgm')
    assert_map_error(tmp_path / 'm.yaml', 'm.yaml', 'image', 'gone.pgm')


def test_unreadable_image(tmp_path):
    (tmp_path / 'junk.pgm').write_bytes(b'this is not an image\x00\x01')
    write_yaml(tmp_path / 'm.yaml', image='junk.pgm')
    assert_map_error(tmp_path / 'm.yaml', 'm.yaml', 'image', 'junk.pgm')


@pytest.mark.parametrize('field', map_io.REQUIRED_FIELDS)
def test_missing_field(tmp_path, field):
    write_pgm(tmp_path / 'm.pgm', [[0]])
    write_yaml(tmp_path / 'm.yaml', drop=(field,))
    assert_map_error(tmp_path / 'm.yaml', 'm.yaml', field, 'missing')


@pytest.mark.parametrize('field, value, shown', [('resolution', 'abc', 'abc'), ('occupied_thresh', 'high', 'high'),
                                                 ('free_thresh', '[1, 2]', '[1, 2]'),
                                                 ('origin', '[0, zero, 0]', 'zero'), ('resolution', '.nan', 'nan')])
def test_non_numeric_field(tmp_path, field, value, shown):
    write_pgm(tmp_path / 'm.pgm', [[0]])
    write_yaml(tmp_path / 'm.yaml', drop=(field,), raw_lines=(f'{field}: {value}',))
    assert_map_error(tmp_path / 'm.yaml', 'm.yaml', f'"{field}"', shown)


@pytest.mark.parametrize('fields, words', [
    ({'occupied_thresh': 0.2, 'free_thresh': 0.6}, ('free_thresh', '0.6', 'occupied_thresh', '0.2')),
    ({'occupied_thresh': 0.5, 'free_thresh': 0.5}, ('free_thresh', '0.5')),
    ({'occupied_thresh': 1.5}, ('occupied_thresh', '1.5')),
    ({'free_thresh': -0.1}, ('free_thresh', '-0.1')),
    ({'resolution': -0.05}, ('resolution', '-0.05')),
    ({'resolution': 0}, ('resolution', '0')),
    ({'negate': 2}, ('negate', '2')),
    ({'mode': 'fancy'}, ('mode', 'fancy')),
    ({'origin': (0, 0)}, ('origin', '[0, 0]')),
])
def test_bad_values(tmp_path, fields, words):
    write_pgm(tmp_path / 'm.pgm', [[0]])
    origin = fields.pop('origin', None)
    path = write_yaml(tmp_path / 'm.yaml', **fields) if origin is None else \
        write_yaml(tmp_path / 'm.yaml', drop=('origin',), raw_lines=(f'origin: {list(origin)}',), **fields)
    assert_map_error(path, 'm.yaml', *words)


# ---------------------------------------------------------------- save_map

def sample_map():
    data = np.zeros((4, 5), dtype=np.int8)
    data[0, :] = 100
    data[2, 1:3] = -1
    data[3, 4] = 100
    return OccupancyMap(data, 0.05, (-1.25, 2.5, 0.3))


def test_save_map_round_trip(tmp_path):
    original = sample_map()
    yaml_path = save_map(original, str(tmp_path / 'saved'))
    assert yaml_path == str(tmp_path / 'saved.yaml')
    assert (tmp_path / 'saved.pgm').is_file()
    loaded = load_map(yaml_path)
    np.testing.assert_array_equal(loaded.data, original.data)
    assert loaded.resolution == pytest.approx(original.resolution)
    np.testing.assert_allclose(loaded.origin, original.origin, atol=1e-6)
    # map_saver's pixel values, image row 0 = top = data row 3
    img = cv2.imread(str(tmp_path / 'saved.pgm'), cv2.IMREAD_UNCHANGED)
    np.testing.assert_array_equal(img[0], [254, 254, 254, 254, 0])
    np.testing.assert_array_equal(img[1], [254, 205, 205, 254, 254])
    np.testing.assert_array_equal(img[3], [0, 0, 0, 0, 0])



def test_save_map_sorts_cells_with_map_savers_thresholds_and_reads_back_trinary(tmp_path):
    """map_saver's defaults: >= 65 occupied, <= 25 free; the YAML reads the three greys back, not the thresholds."""
    probabilities = OccupancyMap(np.array([[0, 10, 25, 26, 64, 65, 100, -1]], np.int8), 0.1)
    loaded = load_map(save_map(probabilities, str(tmp_path / 'p')))
    np.testing.assert_array_equal(loaded.data, [[0, 0, 0, -1, -1, 100, 100, -1]])
    meta = yaml.safe_load((tmp_path / 'p.yaml').read_text())
    assert (meta['occupied_thresh'], meta['free_thresh']) == (0.65, 0.196)
    strict = load_map(save_map(probabilities, str(tmp_path / 's'), threshold_occupied=90, threshold_free=5))
    np.testing.assert_array_equal(strict.data, [[0, -1, -1, -1, -1, -1, 100, -1]])
    with pytest.raises(ValueError, match='threshold_free'):
        save_map(probabilities, str(tmp_path / 'bad'), threshold_occupied=20, threshold_free=30)
    assert not (tmp_path / 'bad.pgm').exists()


def test_save_map_keeps_every_digit_of_a_far_origin(tmp_path):
    """A map in UTM-scale coordinates reads back at the same place (6 significant digits moved it 0.33 m)."""
    far = OccupancyMap(sample_map().data, 0.05, (412345.67, -1234.5625, 0.123456789))
    loaded = load_map(save_map(far, str(tmp_path / 'far')))
    assert loaded.origin == far.origin and loaded.resolution == far.resolution

def test_save_map_failing_write_leaves_no_partial_file(tmp_path, monkeypatch):
    old = sample_map()
    save_map(old, str(tmp_path / 'm'))
    before = {p: (tmp_path / p).read_bytes() for p in ('m.pgm', 'm.yaml')}

    def broken_fsync(fd):
        raise OSError(28, 'No space left on device')

    monkeypatch.setattr(map_io.os, 'fsync', broken_fsync)
    new = OccupancyMap(np.full((30, 40), 100, np.int8), 0.1)
    with pytest.raises(OSError):
        save_map(new, str(tmp_path / 'm'))
    assert sorted(os.listdir(tmp_path)) == ['m.pgm', 'm.yaml']  # no temporary files left behind
    for p, content in before.items():
        assert (tmp_path / p).read_bytes() == content  # the old map is intact
    monkeypatch.undo()
    np.testing.assert_array_equal(load_map(tmp_path / 'm.yaml').data, old.data)


def test_save_map_into_missing_folder_fails_cleanly(tmp_path):
    with pytest.raises(OSError):
        save_map(sample_map(), str(tmp_path / 'no' / 'such' / 'dir' / 'm'))
    assert os.listdir(tmp_path) == []
