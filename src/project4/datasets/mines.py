"""Paris Mines Tech rover log (CoreSLAM / BreezySLAM `exp1.dat`): wheel encoders and URG-04LX scans.

One line per scan (~10 Hz): token 0 the timestamp [us], tokens 2 and 3 the cumulative left and right wheel
encoder counts, tokens 24 ... 24 + 681 the 682 ranges [mm] (0 = no return); the other tokens are not used.

The rover (BreezySLAM's `Rover`): wheel radius 77 mm, half axle 165 mm, 2000 ticks per wheel revolution
(BreezySLAM converts ticks * 180 / 2000 to degrees but also doubles its ds and dtheta, which cancels).
The laser (BreezySLAM's `MinesLaser`, a Hokuyo URG-04LX): 682 beams over 240 deg, counter-clockwise from
the right (beam 0 at -120 deg), ranges 0.02-5.6 m (CoreSLAM uses 4 m for "no detection"), mounted
145 mm ahead of the axle centre; CoreSLAM skips the first and last 70 beams (detection margin).
"""
from typing import NamedTuple

import numpy as np

from project4.datasets.errors import DatasetError
from project4.mapping.dead_reckoning import travel_from_ticks

WHEEL_RADIUS = 0.077            # [m]
WHEEL_SEPARATION = 0.330        # [m] (2 x half axle)
TICKS_PER_REV = 2000
N_BEAMS = 682
FIELD_OF_VIEW = np.radians(240.0)          # [rad]
ANGLE_MIN = -0.5 * FIELD_OF_VIEW           # [rad] beam 0
ANGLE_INCREMENT = FIELD_OF_VIEW / (N_BEAMS - 1)   # [rad]
RANGE_MIN = 0.02                # [m] URG-04LX; smaller readings (1-19 mm) are its error codes
RANGE_MAX = 5.6                 # [m] URG-04LX (exp1.dat reaches 5.56 m)
NO_DETECTION_RANGE = 4.0        # [m] CoreSLAM's stand-in range for a beam without return
LASER_OFFSET = 0.145            # [m] laser ahead of base (axle centre), along x
DETECTION_MARGIN = 70           # beams at each end that CoreSLAM ignores
_FIRST_RANGE = 24


class MinesLog(NamedTuple):
    """The rover log. t (N,) [s] from the first line; ticks (N, 2) int cumulative (left, right);
    ranges (N, 682) float [m], NaN where the laser gave no return (0); t0 [s] first timestamp."""
    t: np.ndarray
    ticks: np.ndarray
    ranges: np.ndarray
    t0: float

    @property
    def angles(self):
        """Beam angles (682,) [rad] in the laser frame (x forward, y left)."""
        return scan_angles()


def scan_angles():
    """Beam angles (682,) [rad] of a URG-04LX scan, laser frame, beam 0 at -120 deg."""
    return ANGLE_MIN + ANGLE_INCREMENT * np.arange(N_BEAMS)


def load_mines(path, max_scans=None):
    """Read exp1.dat (or any log of that format); `max_scans` reads only the first lines."""
    rows = []
    try:
        with open(path, 'rt') as f:
            for lineno, line in enumerate(f, 1):
                if max_scans is not None and len(rows) >= max_scans:
                    break
                tokens = line.split()
                if not tokens:
                    continue
                if len(tokens) < _FIRST_RANGE + N_BEAMS:
                    raise DatasetError(f'{path}:{lineno}: {len(tokens)} tokens, '
                                       f'expected >= {_FIRST_RANGE + N_BEAMS}')
                try:
                    rows.append([int(tokens[0]), int(tokens[2]), int(tokens[3])]
                                + [int(v) for v in tokens[_FIRST_RANGE:_FIRST_RANGE + N_BEAMS]])
                except ValueError as e:
                    raise DatasetError(f'{path}:{lineno}: {e}') from None
    except (OSError, UnicodeDecodeError) as e:
        raise DatasetError(f'{path}: cannot read: {e}') from None
    if not rows:
        raise DatasetError(f'{path}: no scan lines')
    data = np.array(rows, dtype=np.int64)
    stamp_us = data[:, 0]
    if np.any(np.diff(stamp_us) <= 0):
        bad = int(np.argmax(np.diff(stamp_us) <= 0)) + 2
        raise DatasetError(f'{path}:{bad}: timestamp does not increase')
    ranges = data[:, 3:] * 1e-3
    ranges = np.where(data[:, 3:] == 0, np.nan, ranges)
    t0 = stamp_us[0] * 1e-6
    return MinesLog((stamp_us - stamp_us[0]) * 1e-6, data[:, 1:3].copy(), ranges, float(t0))


def wheel_travel(log, wheel_radius=WHEEL_RADIUS, ticks_per_rev=TICKS_PER_REV):
    """(ds_left, ds_right) (N - 1,) [m]: each wheel's travel between consecutive scans."""
    d = np.diff(log.ticks, axis=0)
    return travel_from_ticks(d[:, 0], ticks_per_rev, wheel_radius), travel_from_ticks(d[:, 1], ticks_per_rev,
                                                                                      wheel_radius)
