"""Global localization judged place by place (issue #19's two targets).

1. *As fast as the scans allow.* For a start place p, d*(p) is the travel after which the untempered
   log-likelihood ratio of the true path over its best rigid rival stays above a threshold (tools/alias_evidence,
   project4.localization.observability): before d*(p) no filter can be sure, so a filter is judged by the travel
   it needs beyond d*(p). A run meets the target when it is within the tolerance (0.25 m, 0.1 rad) for good by
   d*(p) + margin of travel.
2. *Never sure of a wrong answer.* A published pose whose covariance claims a position std below `max_std`
   while the estimate is more than `min_error` from the truth is confident and wrong; the count must be 0.

The claimed position std is the square root of the largest eigenvalue of the covariance's x-y block: the
pose claims to be within that std in every direction, so a mirror pair of hypotheses (a long, thin spread)
claims nothing. Units: metres along the drive, metres of position error.

Only numpy: the inputs are the JSON rows that tools/alias_evidence and tools/eval_localization write.
"""
from typing import Dict, List, NamedTuple, Optional, Sequence

import numpy as np

MAX_STD = 0.5     # [m] a claimed position std below this is a confident claim
MIN_ERROR = 1.0   # [m] ... that is wrong when the estimate is further than this from the truth
MARGIN = 1.5      # [m] travel allowed beyond d*(p)
PLACE_MATCH = 0.05  # [m] a run and a d*(p) of starts this close are at the same place


def claimed_std(cov):
    """[m] the position std a pose covariance (3, 3) (x, y, yaw) claims: sqrt of the largest eigenvalue of its
    x-y block (NaN for a non-finite covariance)."""
    xy = np.asarray(cov, dtype=float)[:2, :2]
    if not np.all(np.isfinite(xy)):
        return float('nan')
    return float(np.sqrt(max(np.linalg.eigvalsh(0.5 * (xy + xy.T)).max(), 0.0)))


def confident_wrong(position_error, claimed, max_std=MAX_STD, min_error=MIN_ERROR):
    """How many published poses are confident and wrong: claimed (K,) std [m] (NaN where no pose was
    published) below max_std while position_error (K,) [m] exceeds min_error."""
    err = np.asarray(position_error, dtype=float)
    std = np.asarray(claimed, dtype=float)
    if err.shape != std.shape:
        raise ValueError(f'position_error {err.shape} and claimed {std.shape} differ in shape')
    published = np.isfinite(std)
    return int(np.count_nonzero(published & (std < max_std) & (err > min_error)))


class Place(NamedTuple):
    """One start place: its index, where it lies [m along the centre line], d*(p) [m] (None: never told apart
    within the travel examined), the travel [m] each run needed to be right for good (None: never), and whether
    each met d*(p) + margin (None: not judged, the place was never told apart)."""
    place: int
    start_m: float
    told_apart_m: Optional[float]
    needed_m: List[Optional[float]]
    met: List[Optional[bool]]


def run_meets(needed_m, told_apart_m, margin=MARGIN):
    """Whether a run was right for good by d*(p) + margin; None (not judged) at a place that the scans never
    told apart within the examined travel, where no filter can be asked to be sure."""
    if told_apart_m is None:
        return None
    return needed_m is not None and needed_m <= told_apart_m + margin


def places(told_apart: Dict[float, Optional[float]], runs: Sequence[dict], margin=MARGIN):
    """[Place] from told_apart {start [m along the centre line]: d*(p) [m] or None} and the runs (dicts with
    'place', 'start_m' and 'converged_after_m'), in place order; a run takes the d*(p) of the start within
    PLACE_MATCH of its own. ValueError for a run with no such start."""
    starts = np.array(sorted(told_apart), dtype=float)
    by_place: Dict[int, List[dict]] = {}
    for run in runs:
        by_place.setdefault(int(run['place']), []).append(run)
    out = []
    for p in sorted(by_place):
        start = float(by_place[p][0]['start_m'])
        k = int(np.argmin(np.abs(starts - start))) if starts.size else -1
        if k < 0 or abs(starts[k] - start) > PLACE_MATCH:
            raise ValueError(f'runs at place {p} ({start:.2f} m) without a d*(p) within {PLACE_MATCH} m')
        d = told_apart[float(starts[k])]
        needed = [r['converged_after_m'] for r in by_place[p]]
        out.append(Place(p, start, d, needed, [run_meets(n, d, margin) for n in needed]))
    return out


def share_met(rows: Sequence[Place]):
    """(judged runs that met target 1, judged runs)."""
    judged = [m for r in rows for m in r.met if m is not None]
    return sum(judged), len(judged)
