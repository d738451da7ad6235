"""Track files: a map_server map (YAML + trinary PGM) whose YAML may carry extra keys (start_pose, direction).

map_server ignores keys it does not know, so a track file serves as an ordinary map. Unlike `save_map`,
the YAML and the image may have unrelated names (the course's `mymap.yaml` names `slam_map.pgm`).
Files are written atomically, the image before the YAML.
"""
import os

import numpy as np
import yaml

from project4.maps.errors import MapError
from project4.maps.map_io import (THRESHOLD_FREE, THRESHOLD_OCCUPIED, TRINARY_FREE_THRESH, TRINARY_OCCUPIED_THRESH,
                                  _atomic_write, occupancy_to_image, read_map_yaml)


def save_track(occupancy_map, yaml_path, image_path=None, extra=None, threshold_occupied=THRESHOLD_OCCUPIED,
               threshold_free=THRESHOLD_FREE):
    """Write the map as a trinary PGM (254 free, 0 occupied, 205 unknown) and a map_server YAML.

    yaml_path: the YAML to write; image_path: the PGM (default: yaml_path with `.pgm`), named in the
    YAML relative to the YAML's folder when it lies there. extra: dict of further YAML keys (plain
    Python/numpy scalars and sequences). Returns the YAML path.
    """
    yaml_path = os.fspath(yaml_path)
    image_path = os.path.splitext(yaml_path)[0] + '.pgm' if image_path is None else os.fspath(image_path)
    img = occupancy_to_image(occupancy_map.data, threshold_occupied, threshold_free)
    header = (f'P5\n# CREATOR: project4 {occupancy_map.resolution:.3f} m/pix\n'
              f'{img.shape[1]} {img.shape[0]}\n255\n').encode('ascii')
    _atomic_write(image_path, lambda f: (f.write(header), f.write(img.tobytes())))
    yaml_dir = os.path.dirname(os.path.abspath(yaml_path))
    image_dir = os.path.dirname(os.path.abspath(image_path))
    image_name = os.path.basename(image_path) if image_dir == yaml_dir else os.path.abspath(image_path)
    x, y, yaw = occupancy_map.origin
    lines = [f'image: {image_name}', f'resolution: {float(occupancy_map.resolution)!r}',
             f'origin: [{float(x)!r}, {float(y)!r}, {float(yaw)!r}]', 'negate: 0',   # repr: reads back exactly
             f'occupied_thresh: {TRINARY_OCCUPIED_THRESH}', f'free_thresh: {TRINARY_FREE_THRESH}']
    for key, value in (extra or {}).items():
        lines.append(yaml.safe_dump({key: _plain(value)}, default_flow_style=True, width=1000).strip()[1:-1])
    text = '\n'.join(lines) + '\n'
    _atomic_write(yaml_path, lambda f: f.write(text.encode('utf-8')))
    return yaml_path


def _plain(value):
    """numpy scalars/arrays -> Python floats/ints/lists, rounded floats for a readable YAML."""
    if isinstance(value, (np.ndarray, list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return round(float(value), 6)
    if isinstance(value, np.integer):
        return int(value)
    return value


def read_start_pose(yaml_path):
    """The `start_pose: [x, y, yaw]` [m, m, rad] of a track YAML as a (3,) array; MapError if absent or bad."""
    read_map_yaml(yaml_path)  # the file must also be a valid map
    with open(yaml_path, 'r', encoding='utf-8') as f:
        doc = yaml.safe_load(f)
    value = doc.get('start_pose')
    if value is None:
        raise MapError(f'{yaml_path}: field "start_pose" is missing')
    try:
        pose = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise MapError(f'{yaml_path}: field "start_pose" must be [x, y, yaw], got {value!r}') from None
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise MapError(f'{yaml_path}: field "start_pose" must be [x, y, yaw] of finite numbers, got {value!r}')
    return pose
