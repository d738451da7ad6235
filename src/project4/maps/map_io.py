"""map_server's map format: a YAML file naming a PGM/PNG image, read and written with its semantics.

YAML fields (as ROS map_server): image (path relative to the YAML), resolution [m/cell],
origin [x, y, yaw], negate (0/1), occupied_thresh, free_thresh, mode (trinary | scale | raw, default
trinary). With p = (255 - v) / 255 for pixel value v (v -> 255 - v first when negate): p > occupied_thresh
is occupied (100), p < free_thresh free (0), anything between unknown (-1) in trinary mode or
1 + 98 (p - free) / (occ - free) in scale mode; raw mode keeps v. Image row 0 is the top of the map.

`save_map` writes what map_saver writes (trinary: free 254, occupied 0, unknown 205), through temporary
files renamed into place, so an interrupted save never leaves half a map.
"""
import os
import tempfile

import cv2
import numpy as np
import yaml

from project4.maps.errors import MapError
from project4.maps.occupancy import OccupancyMap

MODES = ('trinary', 'scale', 'raw')
REQUIRED_FIELDS = ('image', 'resolution', 'origin', 'negate', 'occupied_thresh', 'free_thresh')


def read_map_yaml(yaml_path):
    """Parse and check a map YAML; returns a dict with absolute `image` path and typed fields."""
    yaml_path = os.fspath(yaml_path)
    try:
        with open(yaml_path, 'r', encoding='utf-8') as f:
            doc = yaml.safe_load(f)
    except FileNotFoundError:
        raise MapError(f'{yaml_path}: map file not found') from None
    except (OSError, yaml.YAMLError) as e:
        raise MapError(f'{yaml_path}: cannot read map YAML: {str(e).splitlines()[0]}') from None
    if not isinstance(doc, dict):
        raise MapError(f'{yaml_path}: expected a YAML mapping of map fields, got {type(doc).__name__}')
    for field in REQUIRED_FIELDS:
        if field not in doc:
            raise MapError(f'{yaml_path}: field "{field}" is missing')

    def number(field, value):
        try:
            out = float(value)
        except (TypeError, ValueError):
            raise MapError(f'{yaml_path}: field "{field}" must be a number, got {value!r}') from None
        if not np.isfinite(out):
            raise MapError(f'{yaml_path}: field "{field}" must be finite, got {value!r}')
        return out

    meta = {'yaml': yaml_path}
    image = doc['image']
    if not isinstance(image, str) or not image:
        raise MapError(f'{yaml_path}: field "image" must be a file name, got {image!r}')
    meta['image'] = image if os.path.isabs(image) else os.path.join(os.path.dirname(os.path.abspath(yaml_path)), image)
    meta['resolution'] = number('resolution', doc['resolution'])
    if meta['resolution'] <= 0:
        raise MapError(f'{yaml_path}: field "resolution" must be positive, got {doc["resolution"]!r}')
    origin = doc['origin']
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise MapError(f'{yaml_path}: field "origin" must be [x, y, yaw], got {origin!r}')
    meta['origin'] = tuple(number('origin', v) for v in origin)
    negate = doc['negate']
    if negate not in (0, 1, True, False):
        raise MapError(f'{yaml_path}: field "negate" must be 0 or 1, got {negate!r}')
    meta['negate'] = bool(negate)
    meta['occupied_thresh'] = number('occupied_thresh', doc['occupied_thresh'])
    meta['free_thresh'] = number('free_thresh', doc['free_thresh'])
    for field in ('occupied_thresh', 'free_thresh'):
        if not 0.0 <= meta[field] <= 1.0:
            raise MapError(f'{yaml_path}: field "{field}" must lie in [0, 1], got {doc[field]!r}')
    if meta['free_thresh'] >= meta['occupied_thresh']:
        raise MapError(f'{yaml_path}: field "free_thresh" ({meta["free_thresh"]}) must be below '
                       f'occupied_thresh ({meta["occupied_thresh"]})')
    mode = doc.get('mode', 'trinary')
    if mode not in MODES:
        raise MapError(f'{yaml_path}: field "mode" must be one of {", ".join(MODES)}, got {mode!r}')
    meta['mode'] = mode
    return meta


def _read_image(path, yaml_path, mode='scale'):
    """The image as (rows, cols) mean colour and (rows, cols) alpha (255 where the image has none).

    As map_server, trinary mode averages an alpha channel in with the colour channels.
    """
    if not os.path.isfile(path):
        raise MapError(f'{yaml_path}: field "image": file {path} not found')
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise MapError(f'{yaml_path}: field "image": {path} is not a readable PGM/PNG image')
    if img.dtype != np.uint8:
        img = (img.astype(np.float64) * (255.0 / np.iinfo(img.dtype).max)).round().astype(np.uint8)
    if img.ndim == 2:
        return img.astype(np.float64), np.full(img.shape, 255, np.uint8)
    channels = img.shape[2]
    if channels in (2, 4):
        colour = img.mean(axis=2) if mode == 'trinary' else img[:, :, :channels - 1].mean(axis=2)
        return colour, img[:, :, channels - 1]
    return img.mean(axis=2), np.full(img.shape[:2], 255, np.uint8)


def image_to_occupancy(colour, alpha, negate, occupied_thresh, free_thresh, mode):
    """Pixel values (image row order) -> OccupancyGrid values (row 0 at the bottom), map_server's rules."""
    colour = np.asarray(colour, dtype=np.float64)
    if negate:
        colour = 255.0 - colour
    if mode == 'raw':
        values = colour.astype(np.int64).astype(np.int8)  # wraps like the C++ int8 cast
    else:
        occ = (255.0 - colour) / 255.0
        values = np.full(colour.shape, -1, dtype=np.int8)
        between = (occ <= occupied_thresh) & (occ >= free_thresh)
        if mode == 'scale':
            ratio = (occ - free_thresh) / (occupied_thresh - free_thresh)
            scaled = between & (np.asarray(alpha) > 0)
            values[scaled] = (1 + 98 * ratio[scaled]).astype(np.int8)
        values[occ > occupied_thresh] = 100
        values[occ < free_thresh] = 0
    return np.flipud(values).copy()


def load_map(yaml_path):
    """Load a map_server map (YAML + image) as an OccupancyMap; raises MapError naming file, field, value."""
    meta = read_map_yaml(yaml_path)
    colour, alpha = _read_image(meta['image'], meta['yaml'], meta['mode'])
    data = image_to_occupancy(colour, alpha, meta['negate'], meta['occupied_thresh'],
                              meta['free_thresh'], meta['mode'])
    return OccupancyMap(data, meta['resolution'], meta['origin'])


# A trinary image's YAML: 0 (p = 1) reads occupied, 205 (p = 0.196) unknown, 254 (p = 0.004) free. map_saver
# writes these whatever thresholds sorted the cells.
TRINARY_OCCUPIED_THRESH = 0.65
TRINARY_FREE_THRESH = 0.196
# map_saver's thresholds [percent] that sort OccupancyGrid cells into those three
THRESHOLD_OCCUPIED = 65
THRESHOLD_FREE = 25


def occupancy_to_image(data, threshold_occupied=THRESHOLD_OCCUPIED, threshold_free=THRESHOLD_FREE):
    """OccupancyGrid values [percent] -> map_saver's trinary PGM pixels (image row order: row 0 at the top).

    Cells >= threshold_occupied are black (0), known cells <= threshold_free white (254), the rest grey (205);
    map_saver's defaults.
    """
    if not 0 <= threshold_free < threshold_occupied <= 100:
        raise ValueError(f'need 0 <= threshold_free < threshold_occupied <= 100 [percent], '
                         f'got {threshold_free}, {threshold_occupied}')
    data = np.asarray(data)
    img = np.full(data.shape, 205, dtype=np.uint8)
    img[(data >= 0) & (data <= threshold_free)] = 254
    img[data >= threshold_occupied] = 0
    return np.flipud(img).copy()


def _atomic_write(path, write):
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix='.' + os.path.basename(path) + '.', dir=directory)
    try:
        with os.fdopen(fd, 'wb') as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
            os.fchmod(f.fileno(), 0o644)  # mkstemp makes 0600; a saved map is readable like map_saver's
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def save_map(occupancy_map, basename, threshold_occupied=THRESHOLD_OCCUPIED, threshold_free=THRESHOLD_FREE):
    """Write `basename`.pgm and `basename`.yaml as map_saver does; returns the YAML path.

    threshold_occupied / threshold_free [percent] sort the cells as `occupancy_to_image` does; the YAML
    carries the trinary thresholds that read the image back. Each file is written to a temporary name and
    renamed, the image before the YAML, so a reader never sees a YAML pointing at a partial image.
    """
    basename = os.fspath(basename)
    pgm_path, yaml_path = basename + '.pgm', basename + '.yaml'
    img = occupancy_to_image(occupancy_map.data, threshold_occupied, threshold_free)
    header = f'P5\n# CREATOR: project4 map_saver {occupancy_map.resolution:.3f} m/pix\n{img.shape[1]} {img.shape[0]}\n255\n'
    _atomic_write(pgm_path, lambda f: (f.write(header.encode('ascii')), f.write(img.tobytes())))
    x, y, yaw = occupancy_map.origin
    # repr: the shortest text that reads back as the same float (%g kept 6 digits: 0.33 m at UTM scale)
    text = (f'image: {os.path.basename(pgm_path)}\nresolution: {float(occupancy_map.resolution)!r}\n'
            f'origin: [{float(x)!r}, {float(y)!r}, {float(yaw)!r}]\nnegate: 0\n'
            f'occupied_thresh: {TRINARY_OCCUPIED_THRESH}\nfree_thresh: {TRINARY_FREE_THRESH}\n')
    _atomic_write(yaml_path, lambda f: f.write(text.encode('ascii')))
    return yaml_path
