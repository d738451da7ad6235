"""Evaluation of localization on logs: map-consistency and convergence metrics, offline AMCL replay, plots.

`metrics` has the numbers (share of beam endpoints near a wall, convergence time and distance), `replay`
drives the AMCL library over a `project4.datasets.LaserLog` faster than real time, `plotting` draws a
trajectory over a map (matplotlib Agg; only tools call it). `fault_drill` holds the fault drill's table and
scores one run of it (tools/fault_drill); `soak` scores a many-lap run (tools/soak) from the nodes' CPU and memory
that `process_usage` samples from /proc.

The results every benchmark and evaluation writes (`results`) are exported here; the other modules are imported
by name (they pull in the components they score).
"""
from project4.evaluation.results import load_results, meets_target, metric, read_result, write_result

__all__ = ['load_results', 'meets_target', 'metric', 'read_result', 'write_result']
