"""CARMEN laser logs (the Radish / Freiburg "corrected" logs): FLASER scans with odometry, and the reference.

Lines used (CARMEN's log format; '#' comments and other messages are skipped):
    FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta ipc_timestamp host logger_timestamp
    ODOM x y theta tv rv accel ipc_timestamp host logger_timestamp
In the corrected logs (GMapping's output) x, y, theta of a FLASER line (== odom_*) is the corrected pose,
and the ODOM lines after a scan restart at that pose and then move by raw odometry until the next scan
(see ../shared/data/logs/carmen/SOURCES.md). So the raw odometry increment from scan k - 1 to scan k is
relative(pose_{k-1}, last ODOM before scan k), and chaining these gives a dead-reckoned odometry track.
The corrected poses are GMapping's trajectory: a reference to compare with, not ground truth.

The front laser (SICK) spans 180 deg with n beams: beam i at -pi/2 + i * pi / (n - 1) for n = 181,
or pi / n spacing centred for n = 180 / 360 (as CARMEN's laser config); it sits at the base origin
(robot_frontlaser_offset 0 in these logs).

"No return" readings: the SICK writes them as error codes 81.83 / 81.91 m (intel, csail, freiburg), while
some loggers clipped them at their own maximum instead (aces: exactly 50 m). load_carmen sets readings at
or beyond the log's no-return value (no_return_value) to inf: invalid ("no return"), never a wall.
"""
import gzip
from typing import NamedTuple

import numpy as np

from project4.datasets.errors import DatasetError
from project4.datasets.laser_log import LaserLog
from project4.geometry import compose, relative

SICK_RANGE_MAX = 80.0   # [m] (readings at or beyond this: no return)
SICK_RANGE_MIN = 0.0
SICK_NO_RETURN = 81.83  # [m] the smallest of the SICK's error readings (81.83, 81.91)
CLIP_MIN = 20.0         # [m] a log's largest reading counts as a logger's clip value only from this range on
CLIP_MIN_COUNT = 2      # ... and only if it occurs at least this many times exactly
MAX_TIME_BACK = 1.0     # [s] the intel log's stamps go back by up to 0.86 s, four times in 910 scans


class CarmenLog(NamedTuple):
    """log: LaserLog with the raw-odometry poses at each scan; reference: (K, 3) corrected poses;
    held_stamps: how many scans were stamped before an earlier scan and got that scan's stamp."""
    log: LaserLog
    reference: np.ndarray
    held_stamps: int


def _open(path):
    path = str(path)
    return gzip.open(path, 'rt') if path.endswith('.gz') else open(path, 'r')


def beam_angles(n):
    """(angle_min, angle_increment) [rad] of a 180 deg SICK scan with n beams."""
    if n % 2 == 1:
        inc = np.pi / (n - 1)
        return -np.pi / 2, inc
    inc = np.pi / n
    return -np.pi / 2 + inc / 2, inc


def no_return_value(ranges):
    """The "no return" reading [m] of a log's ranges (any shape): readings >= it carry no return.

    SICK_NO_RETURN if any reading reaches it; else the largest reading if it is a logger's clip value
    (>= CLIP_MIN and occurring at least CLIP_MIN_COUNT times exactly, as aces' 50 m); else inf (none).
    """
    r = np.asarray(ranges, dtype=float)
    r = r[np.isfinite(r)]
    if r.size == 0:
        return np.inf
    top = float(r.max())
    if top >= SICK_NO_RETURN:
        return SICK_NO_RETURN
    if top >= CLIP_MIN and np.count_nonzero(r == top) >= CLIP_MIN_COUNT:
        return top
    return np.inf


def load_carmen(path, max_scans=None, laser_offset=0.0, no_return=None, max_time_back=MAX_TIME_BACK):
    """Read a CARMEN log with FLASER + ODOM lines -> CarmenLog (see the module docstring).

    max_scans: keep only the first this many scans. no_return [m]: readings at or beyond it become inf
    (None: no_return_value of the scans read). A scan stamped up to max_time_back [s] before the latest
    earlier stamp gets that stamp (logger jitter); one further back is an error. Raises DatasetError
    (file, line, field) on bad input.
    """
    if not max_time_back >= 0:
        raise ValueError(f'max_time_back must be >= 0 [s], got {max_time_back!r}')
    poses, times, scans, odom_before, line_numbers = [], [], [], [], []
    last_odom = None
    n_beams = None
    try:
        with _open(path) as f:
            for lineno, line in enumerate(f, 1):
                if line.startswith('ODOM '):
                    tok = line.split()
                    try:
                        last_odom = np.array([float(tok[1]), float(tok[2]), float(tok[3])])
                    except (IndexError, ValueError):
                        raise DatasetError(f'{path}:{lineno}: bad ODOM line') from None
                elif line.startswith('FLASER '):
                    tok = line.split()
                    try:
                        n = int(tok[1])
                        ranges = np.array(tok[2:2 + n], dtype=float)
                        rest = tok[2 + n:]
                        pose = np.array([float(rest[0]), float(rest[1]), float(rest[2])])
                        stamp = float(rest[6])
                    except (IndexError, ValueError):
                        raise DatasetError(f'{path}:{lineno}: bad FLASER line') from None
                    if ranges.size != n:
                        raise DatasetError(f'{path}:{lineno}: FLASER says {n} beams but has {ranges.size}')
                    if n_beams is None:
                        n_beams = n
                    elif n != n_beams:
                        raise DatasetError(f'{path}:{lineno}: FLASER has {n} beams, earlier scans {n_beams}')
                    poses.append(pose)
                    times.append(stamp)
                    line_numbers.append(lineno)
                    scans.append(ranges)
                    odom_before.append(pose if last_odom is None else last_odom)
                    last_odom = pose
                    if max_scans is not None and len(scans) >= max_scans:
                        break
    except (OSError, EOFError, UnicodeDecodeError) as e:     # EOFError: a truncated .gz
        raise DatasetError(f'{path}: cannot read: {e}') from None
    if not scans:
        raise DatasetError(f'{path}: no FLASER lines')
    reference = np.array(poses)
    # raw odometry: chain the increments (pose_{k-1} -> odometry just before scan k)
    odom = np.empty_like(reference)
    odom[0] = reference[0]
    inc = relative(reference[:-1], np.array(odom_before[1:]).reshape(-1, 3))
    for k in range(1, len(reference)):  # chaining is sequential by nature
        odom[k] = compose(odom[k - 1], inc[k - 1])
    stamps = np.array(times)
    times = np.maximum.accumulate(stamps)
    back = times - stamps
    if np.any(back > max_time_back):
        k = int(np.argmax(back > max_time_back))
        raise DatasetError(f'{path}:{line_numbers[k]}: FLASER stamp {stamps[k]} is {back[k]:.3f} s before an '
                           f'earlier scan\'s (more than {max_time_back} s: not jitter)')
    angle_min, angle_inc = beam_angles(n_beams)
    ranges = np.array(scans)
    limit = no_return_value(ranges) if no_return is None else float(no_return)
    ranges[ranges >= limit] = np.inf
    log = LaserLog(times, odom, ranges, angle_min, angle_inc, SICK_RANGE_MIN, SICK_RANGE_MAX,
                   np.array([laser_offset, 0.0, 0.0]), str(path))
    return CarmenLog(log, reference, int(np.count_nonzero(back > 0)))


def match_scans(ranges, raw_ranges, tolerance=1e-3, window=400, back=50):
    """Index (K,) into raw_ranges (R, N) of the scan equal to each of ranges (K, N) (every reading within
    tolerance [m]; inf / NaN readings compare equal to each other), for a log whose scans are a subset of
    another's (a corrected log's scans among the raw log's), taken in nearly the same order.

    Each scan is searched from `back` scans before the previous match onwards, in a window that grows by
    4x until found; of several equal scans the one nearest the previous match is taken. Raises DatasetError
    when a scan is in no raw scan, or the beam counts differ.
    """
    a = np.asarray(ranges, dtype=float)
    b = np.asarray(raw_ranges, dtype=float)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1]:
        raise DatasetError(f'cannot match scans of shape {a.shape} to raw scans of shape {b.shape}')
    a = np.where(np.isfinite(a), a, -1.0)
    b = np.where(np.isfinite(b), b, -1.0)
    out = np.empty(a.shape[0], dtype=np.int64)
    j = 0
    for k in range(a.shape[0]):   # one search per scan, each vectorized over a window of raw scans
        w, behind = window, back
        while True:
            lo = max(j - behind, 0)
            hit = lo + np.flatnonzero(np.all(np.abs(b[lo:j + w] - a[k]) <= tolerance, axis=1))
            if hit.size:
                out[k] = hit[np.argmin(np.abs(hit - j))]
                j = int(out[k]) + 1
                break
            if lo == 0 and j + w >= b.shape[0]:
                raise DatasetError(f'scan {k} equals no raw scan (within {tolerance} m)')
            w *= 4
            behind = max(behind, w)
    return out
