"""Reader for the CMU Wean Hall localization data (robotdata*.log.gz logs and the wean.dat.gz map).

Log format (instruct.txt of the 16-831 handout): one record per line, lengths in centimetres, angles in
radians, times in seconds from the start of the run:

    O x y theta ts                                  odometry: robot pose in the odometry frame
    L x y theta xl yl thetal r1 .. r180 ts          laser: robot and laser poses (interpolated), 180 ranges

The 180 ranges span 180 degrees counter-clockwise starting from the robot's right, one degree apart
(beam k at -pi/2 + k * pi/180 [rad]). The laser sits 25 cm ahead of the robot centre (xl, yl = x, y +
25 cm along theta in every log). Readings of 8183 or 8191 cm (>= `RANGE_MAX`) are the SICK's no-return codes.

Map format: a header (`robot_specifications->global_mapsize_x 8000` [cm], `resolution 10` [cm/cell],
`global_map[0]: 800 800`) then one text line per x cell, each holding the values of the y cells: -1 is
unknown, a value v in [0, 1] a probability. instruct.txt calls v the probability of occupancy, but the
file itself says otherwise: corridors hold v ~ 1 and walls v ~ 0 (compare wean.gif), and the handout's own
reader (bee-map.c) stores 1 - v. We therefore take P(occupied) = 1 - v and classify it with map_server's
trinary thresholds. The map frame has its origin at the corner of cell (0, 0) and the same axes as the
file's (x cells, y cells); the logs' odometry frame is unrelated to it (global localization finds it).
"""
import gzip
import os

import numpy as np

from project4.datasets.laser_log import LaserLog, LogFormatError
from project4.maps import OccupancyMap

CM = 0.01  # [m] per centimetre
BEAMS = 180
ANGLE_MIN = -np.pi / 2.0  # [rad] first beam: the robot's right
ANGLE_INCREMENT = np.pi / 180.0  # [rad]
RANGE_MIN = 0.0  # [m]
RANGE_MAX = 81.83  # [m] readings at or beyond this are no-return codes (8183, 8191 cm)
LASER_OFFSET = 0.25  # [m] forward of the robot centre
LASER_POSE = np.array([LASER_OFFSET, 0.0, 0.0])  # laser frame in the base frame (x, y, yaw)
FREE_THRESH = 0.196  # map_server defaults, applied to P(occupied) = 1 - v
OCCUPIED_THRESH = 0.65


def _open_text(path):
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise LogFormatError(f'{path}: file not found')
    return gzip.open(path, 'rt', encoding='ascii') if path.endswith('.gz') else open(path, 'r', encoding='ascii')


def _numbered_lines(path):
    """(line number, text) of a text or .gz file; a file that cannot be read is a LogFormatError."""
    try:
        with _open_text(path) as f:
            yield from enumerate(f, start=1)
    except (OSError, EOFError, UnicodeDecodeError) as e:     # EOFError: a truncated .gz
        raise LogFormatError(f'{path}: cannot read: {e}') from None


def read_wean_records(path):
    """Parse a robotdata log into SI units.

    Returns a dict of arrays: `odom_times` (M,) [s], `odom_poses` (M, 3) [m, m, rad]; `laser_times` (K,)
    [s], `robot_poses` (K, 3) and `laser_poses` (K, 3) in the odometry frame [m, m, rad], `ranges` (K, 180)
    [m]. Raises LogFormatError naming the file, the line and the bad field.
    """
    odom, laser = [], []
    for number, line in _numbered_lines(path):
        fields = line.split()
        if not fields:
            continue
        kind, expected = fields[0], {'O': 5, 'L': 8 + BEAMS}.get(fields[0])
        if expected is None:
            raise LogFormatError(f'{path}: line {number}: unknown record type {kind!r} (expected O or L)')
        if len(fields) != expected:
            raise LogFormatError(f'{path}: line {number}: a {kind} record has {expected - 1} numbers, '
                                 f'got {len(fields) - 1}')
        try:
            values = [float(v) for v in fields[1:]]
        except ValueError as e:
            raise LogFormatError(f'{path}: line {number}: {e}') from None
        if not np.all(np.isfinite(values)):
            raise LogFormatError(f'{path}: line {number}: non-finite value in a {kind} record')
        (odom if kind == 'O' else laser).append(values)
    if not laser:
        raise LogFormatError(f'{path}: no laser (L) records')
    o = np.array(odom, dtype=np.float64).reshape(-1, 4)
    l_ = np.array(laser, dtype=np.float64)
    cm_poses = lambda a: np.column_stack([a[:, 0] * CM, a[:, 1] * CM, a[:, 2]])  # noqa: E731
    return {'odom_times': o[:, 3], 'odom_poses': cm_poses(o[:, :3]),
            'laser_times': l_[:, -1], 'robot_poses': cm_poses(l_[:, 0:3]),
            'laser_poses': cm_poses(l_[:, 3:6]), 'ranges': l_[:, 6:6 + BEAMS] * CM}


def read_wean_log(path):
    """A robotdata log as a LaserLog: the laser records with the robot's odometry pose at each."""
    rec = read_wean_records(path)
    times = rec['laser_times']
    if np.any(np.diff(times) < 0):
        bad = int(np.argmax(np.diff(times) < 0)) + 1
        raise LogFormatError(f'{path}: laser record {bad + 1}: time goes backwards '
                             f'({times[bad - 1]:.6f} -> {times[bad]:.6f} s)')
    return LaserLog(times, rec['robot_poses'], rec['ranges'], ANGLE_MIN, ANGLE_INCREMENT, RANGE_MIN,
                    RANGE_MAX, LASER_POSE, name=os.path.basename(os.fspath(path)))


def read_wean_probabilities(path):
    """The map file's raw grid: (size_x, size_y) float64 (row = x cell, column = y cell) and resolution [m]."""
    header = {}
    rows = []
    size = None
    for number, line in _numbered_lines(path):
        text = line.strip()
        if size is None:
            if not text:
                continue
            if text.startswith('global_map[0]:'):
                try:
                    size = tuple(int(v) for v in text.split(':', 1)[1].split())
                except ValueError:
                    size = ()
                if len(size) != 2 or min(size) <= 0:
                    raise LogFormatError(f'{path}: line {number}: bad map size {text!r}')
                continue
            parts = text.split()
            if len(parts) == 2 and parts[0].startswith('robot_specifications->'):
                header[parts[0].split('->', 1)[1]] = parts[1]
                continue
            raise LogFormatError(f'{path}: line {number}: unexpected header line {text!r}')
        if not text:
            continue
        try:
            row = np.array(text.split(), dtype=np.float64)
        except ValueError as e:
            raise LogFormatError(f'{path}: line {number}: {e}') from None
        if row.size != size[1]:
            raise LogFormatError(f'{path}: line {number}: expected {size[1]} values, got {row.size}')
        rows.append(row)
    if size is None:
        raise LogFormatError(f'{path}: no "global_map[0]: <size_x> <size_y>" line')
    if len(rows) != size[0]:
        raise LogFormatError(f'{path}: expected {size[0]} map rows, got {len(rows)}')
    try:
        resolution = float(header.get('resolution', '10')) * CM
    except ValueError:
        raise LogFormatError(f'{path}: field "resolution" must be a number, got {header["resolution"]!r}') from None
    if not resolution > 0:
        raise LogFormatError(f'{path}: field "resolution" must be positive, got {header["resolution"]!r}')
    grid = np.vstack(rows)
    bad = ~(np.isclose(grid, -1.0) | ((grid >= 0.0) & (grid <= 1.0)))
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise LogFormatError(f'{path}: map cell ({i}, {j}) holds {grid[i, j]!r}; expected -1 or a value in [0, 1]')
    return grid, resolution


def wean_to_occupancy(grid, free_thresh=FREE_THRESH, occupied_thresh=OCCUPIED_THRESH):
    """Wean map values (size_x, size_y) -> OccupancyGrid values (size_y, size_x), row 0 at y = 0.

    P(occupied) = 1 - v for v >= 0: above `occupied_thresh` -> 100, below `free_thresh` -> 0, otherwise
    (and v = -1) -> -1 (unknown), as map_server's trinary mode.
    """
    if not 0.0 <= free_thresh < occupied_thresh <= 1.0:
        raise ValueError(f'need 0 <= free_thresh < occupied_thresh <= 1, got {free_thresh}, {occupied_thresh}')
    grid = np.asarray(grid, dtype=np.float64)
    p_occ = 1.0 - grid
    known = grid >= 0.0
    data = np.full(grid.shape, -1, dtype=np.int8)
    data[known & (p_occ > occupied_thresh)] = 100
    data[known & (p_occ < free_thresh)] = 0
    return data.T.copy()


def read_wean_map(path, free_thresh=FREE_THRESH, occupied_thresh=OCCUPIED_THRESH):
    """wean.dat(.gz) -> OccupancyMap (resolution 0.1 m, origin (0, 0, 0)); see the module docstring."""
    grid, resolution = read_wean_probabilities(path)
    return OccupancyMap(wean_to_occupancy(grid, free_thresh, occupied_thresh), resolution, (0.0, 0.0, 0.0))
