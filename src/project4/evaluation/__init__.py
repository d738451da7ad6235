"""Evaluation of localization on logs: map-consistency and convergence metrics, offline AMCL replay, plots.

`metrics` has the numbers (share of beam endpoints near a wall, convergence time and distance), `replay`
drives the AMCL library over a `project4.datasets.LaserLog` faster than real time, `plotting` draws a
trajectory over a map (matplotlib Agg; only tools call it). `fault_drill` holds the fault drill's table and
scores one run of it (tools/fault_drill).
"""
