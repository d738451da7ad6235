"""The soak's figures from a many-lap tools/evaluate report (with --sample-period): does the stack stay the same
over the laps?

- lap time spread: (max - min) / min of the lap times [%];
- localization drift over the run: the last lap's position RMSE over the first's;
- memory growth: per node, resident memory at the end of the last lap over that at the end of lap 2 (lap 1
  includes start-up: planning, map loading), from the resource sample nearest in simulated time;
- CPU share: per node, the mean CPU seconds per wall second over the samples.
"""
from typing import NamedTuple, Optional

import numpy as np

SPREAD_TARGET = 3.0         # [%] lap time spread
RMSE_RATIO_TARGET = 1.2     # last lap's RMSE at most this times the first's
MEMORY_GROWTH_TARGET = 10.0  # [%] resident memory growth from lap 2 to the last lap, every node
BASELINE_LAP = 2            # memory is compared from the end of this lap on


class SoakFigures(NamedTuple):
    """laps: laps driven; collisions; spread_pct; rmse_first, rmse_last [m] and rmse_ratio; memory_growth_pct
    {node: %} and the largest (worst_node, worst_growth_pct); cpu_share {node: mean share}."""
    laps: int
    collisions: int
    spread_pct: Optional[float]
    rmse_first: Optional[float]
    rmse_last: Optional[float]
    rmse_ratio: Optional[float]
    memory_growth_pct: dict
    worst_node: Optional[str]
    worst_growth_pct: Optional[float]
    cpu_share: dict


def _nearest_rss(rows, sim_time):
    """Resident memory [MB] of the sample nearest sim_time [s] among rows (one node's), or None."""
    rows = [r for r in rows if r.get('sim_s') is not None]
    if not rows:
        return None
    best = min(rows, key=lambda r: abs(r['sim_s'] - sim_time))
    return float(best['rss_mb'])


def soak_figures(report):
    """SoakFigures of a tools/evaluate report dict (lap_times_s, lap_end_times_s, lap_loc_rmse_m, collisions,
    resources)."""
    laps = list(report.get('lap_times_s') or [])
    ends = list(report.get('lap_end_times_s') or [])
    rmse = [v for v in (report.get('lap_loc_rmse_m') or [])]
    spread = 100.0 * (max(laps) - min(laps)) / min(laps) if len(laps) >= 2 and min(laps) > 0 else None
    first = rmse[0] if rmse and rmse[0] is not None else None
    last = rmse[-1] if len(rmse) >= 2 and rmse[-1] is not None else None
    ratio = last / first if first and last is not None else None
    by_node = {}
    for row in report.get('resources') or []:
        by_node.setdefault(row['node'], []).append(row)
    growth, cpu = {}, {}
    for node, rows in sorted(by_node.items()):
        shares = [r['cpu_share'] for r in rows if r.get('cpu_share') is not None]
        if shares:
            cpu[node] = round(float(np.mean(shares)), 4)
        if len(ends) > BASELINE_LAP:
            base, end = _nearest_rss(rows, ends[BASELINE_LAP - 1]), _nearest_rss(rows, ends[-1])
            if base and end is not None:
                growth[node] = round(100.0 * (end - base) / base, 2)
    worst = max(growth, key=growth.get) if growth else None
    return SoakFigures(len(laps), int(report.get('collisions') or 0), spread, first, last, ratio, growth, worst,
                       growth[worst] if worst else None, cpu)


def soak_passes(f: SoakFigures, laps_requested):
    """Whether every soak target holds (all laps driven, 0 collisions, spread, RMSE ratio, memory growth)."""
    return bool(f.laps >= laps_requested and f.collisions == 0
                and f.spread_pct is not None and f.spread_pct <= SPREAD_TARGET
                and f.rmse_ratio is not None and f.rmse_ratio <= RMSE_RATIO_TARGET
                and f.worst_growth_pct is not None and f.worst_growth_pct <= MEMORY_GROWTH_TARGET)
