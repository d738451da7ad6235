"""MIT Killian Court pose graph with laser scans (killian.g2o, as zipped in rtb-data): scans, odometry, reference.

The file (see ../shared/data/logs/mit_killian/SOURCES.md) holds, in order:
    VERTEX_SE2 id x y theta                           the vertex pose [m, m, rad]: a corrected trajectory
    ROBOTLASER1 type start_angle fov angular_res max_range accuracy remission_mode n r_1 .. r_n
                m rem_1 .. rem_m laser_x laser_y laser_theta robot_x robot_y robot_theta
                tv rv forward_safety side_safety turn_axis timestamp host logger_timestamp
                                                      (CARMEN's robot-laser message, one per vertex)
    #SEQUENTIAL EDGES, then EDGE_SE2 i i+1 dx dy dtheta I11 I12 I13 I22 I23 I33 (odometry between
                                                      consecutive vertices, in frame i; not in id order)
    #LOOP EDGES, then EDGE_SE2 i j ... (loop-closure constraints)
The vertex poses are a corrected trajectory: a reference to compare with, not ground truth. The
odometry track is the chain of the sequential edges from the first vertex pose. Beam k of a scan points
at start_angle + k * angular_res [rad] (CARMEN's convention); readings >= max_range are "no return".
The laser pose equals the robot pose in every message of this file, so the laser sits at base_link.
"""
import zipfile
from typing import NamedTuple

import numpy as np

from project4.datasets.errors import DatasetError
from project4.datasets.laser_log import LaserLog
from project4.geometry import compose, wrap_angle

MEMBER = 'killian.g2o'


class KillianLog(NamedTuple):
    """log: LaserLog with the chained-odometry pose at each scan; reference: (K, 3) vertex poses;
    loops: (M, 2) int vertex index pairs (i, j) of the loop edges (indices into the scans)."""
    log: LaserLog
    reference: np.ndarray
    loops: np.ndarray


def _lines(path):
    path = str(path)
    try:
        if path.endswith('.zip'):
            with zipfile.ZipFile(path) as z:
                names = [n for n in z.namelist() if n.endswith(MEMBER) and not n.startswith('__MACOSX')]
                if not names:
                    raise DatasetError(f'{path}: no {MEMBER} in the zip (has {z.namelist()})')
                return z.read(names[0]).decode('ascii', errors='replace').splitlines()
        with open(path, 'r') as f:
            return f.read().splitlines()
    except (OSError, zipfile.BadZipFile, UnicodeDecodeError) as e:
        raise DatasetError(f'{path}: cannot read: {e}') from None


def _laser(tok, where):
    """A ROBOTLASER1 token list -> (start_angle, angular_res, max_range, ranges (n,), stamp)."""
    try:
        start, res, max_range = float(tok[2]), float(tok[4]), float(tok[5])
        n = int(tok[8])
        ranges = np.array(tok[9:9 + n], dtype=float)
        m = int(tok[9 + n])
        rest = tok[10 + n + m:]
        laser_pose = np.array(rest[0:3], dtype=float)
        robot_pose = np.array(rest[3:6], dtype=float)
        stamp = float(rest[11])
    except (IndexError, ValueError):
        raise DatasetError(f'{where}: bad ROBOTLASER1 line') from None
    if ranges.size != n:
        raise DatasetError(f'{where}: ROBOTLASER1 says {n} beams but has {ranges.size}')
    if not np.allclose(laser_pose, robot_pose, atol=1e-6):
        raise DatasetError(f'{where}: laser pose {laser_pose} differs from robot pose {robot_pose} '
                           '(this reader assumes the laser at base_link)')
    return start, res, max_range, ranges, stamp


def load_killian(path, max_scans=None):
    """Read killian.g2o (or the zip holding it) -> KillianLog (see the module docstring).

    max_scans: keep only the first this many vertices (and the loop edges among them).
    Raises DatasetError (file, line, field) on bad or inconsistent input.
    """
    ids, poses, scans, stamps, edges, loops = [], [], [], [], {}, []
    geometry = None
    section = None
    pending = None                      # vertex id waiting for its scan
    for lineno, line in enumerate(_lines(path), 1):
        where = f'{path}:{lineno}'
        if line.startswith('#'):
            section = 'loop' if 'LOOP' in line else ('seq' if 'SEQUENTIAL' in line else section)
            continue
        tok = line.split()
        if not tok:
            continue
        if tok[0] == 'VERTEX_SE2':
            if pending is not None:
                raise DatasetError(f'{where}: vertex {pending} has no ROBOTLASER1 line')
            try:
                vid, pose = int(tok[1]), np.array(tok[2:5], dtype=float)
            except (IndexError, ValueError):
                raise DatasetError(f'{where}: bad VERTEX_SE2 line') from None
            if pose.size != 3:
                raise DatasetError(f'{where}: bad VERTEX_SE2 line')
            if max_scans is not None and len(ids) >= max_scans:
                continue
            ids.append(vid)
            poses.append(pose)
            pending = vid
        elif tok[0] == 'ROBOTLASER1':
            if pending is None:
                if max_scans is not None and len(ids) >= max_scans:
                    continue
                raise DatasetError(f'{where}: ROBOTLASER1 without a VERTEX_SE2 before it')
            start, res, max_range, ranges, stamp = _laser(tok, where)
            if geometry is None:
                geometry = (start, res, max_range, ranges.size)
            elif geometry != (start, res, max_range, ranges.size):
                raise DatasetError(f'{where}: scan geometry {(start, res, max_range, ranges.size)} differs from '
                                   f'the first scan {geometry}')
            scans.append(ranges)
            stamps.append(stamp)
            pending = None
        elif tok[0] == 'EDGE_SE2':
            try:
                i, j, meas = int(tok[1]), int(tok[2]), np.array(tok[3:6], dtype=float)
            except (IndexError, ValueError):
                raise DatasetError(f'{where}: bad EDGE_SE2 line') from None
            if section == 'loop':
                loops.append((i, j))
            else:
                if j != i + 1:
                    raise DatasetError(f'{where}: sequential edge {i} -> {j} does not join consecutive vertices')
                edges[i] = meas
    if pending is not None:
        raise DatasetError(f'{path}: vertex {pending} has no ROBOTLASER1 line')
    if not ids:
        raise DatasetError(f'{path}: no VERTEX_SE2 lines')
    ids = np.array(ids)
    if np.any(ids != ids[0] + np.arange(ids.size)):
        raise DatasetError(f'{path}: vertex ids are not consecutive (first gap after {ids[np.argmax(np.diff(ids) != 1)]})')
    reference = np.array(poses)
    missing = [int(i) for i in ids[:-1] if int(i) not in edges]
    if missing:
        raise DatasetError(f'{path}: no sequential edge from vertex {missing[0]} ({len(missing)} missing)')
    odom = np.empty_like(reference)
    odom[0] = reference[0]
    for k in range(1, ids.size):  # chaining is sequential by nature
        odom[k] = compose(odom[k - 1], edges[int(ids[k - 1])])
    odom[:, 2] = wrap_angle(odom[:, 2])
    times = np.array(stamps)
    if np.any(np.diff(times) < 0):
        bad = int(np.argmax(np.diff(times) < 0))
        raise DatasetError(f'{path}: scan times go backwards at vertex {ids[bad + 1]}')
    start, res, max_range, _ = geometry
    first = int(ids[0])
    loops = np.array([(i - first, j - first) for i, j in loops
                      if first <= i < first + ids.size and first <= j < first + ids.size], dtype=int).reshape(-1, 2)
    log = LaserLog(times, odom, np.array(scans), start, res, 0.0, max_range, np.zeros(3), str(path))
    return KillianLog(log, reference, loops)
