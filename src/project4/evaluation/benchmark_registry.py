"""The results docs/BENCHMARKS.md expects: each benchmark and evaluation, its component and the command that writes it.

tools/render_benchmarks draws one table per component in COMPONENTS order and prints "not run yet" for an entry
whose result file is absent. A result that is not listed here is still shown, under its rows' component.
`long` marks the evaluations outside `make bench` (real nodes, whole logs); the renderer lists when each last ran.
"""
from dataclasses import dataclass

COMPONENTS = ('Simulator', 'Scan matcher', 'AMCL', 'AMCL on real logs', 'Planning', 'SLAM', 'Ground detection',
              'Depth camera and ground map', 'Nodes', 'Faults', 'Soak')
RUN = 'tools/in_workspace '


@dataclass(frozen=True)
class Entry:
    """One expected result: its file stem, its component (a COMPONENTS name), its command, and whether it is long."""
    name: str
    component: str
    command: str
    long: bool = False


ENTRIES = (
    Entry('bench_simulator', 'Simulator', RUN + 'python benchmarks/bench_simulator.py'),
    Entry('bench_sim_node', 'Simulator', RUN + 'python benchmarks/bench_sim_node.py'),
    Entry('bench_scan_matcher', 'Scan matcher', RUN + 'python benchmarks/bench_scan_matcher.py'),
    Entry('eval_scan_matcher', 'Scan matcher',
          RUN + 'python tools/eval_scan_matcher --clutter 0.05 --dropout 0.1 --result', long=True),
    Entry('bench_amcl', 'AMCL', RUN + 'python benchmarks/bench_amcl.py'),
    Entry('eval_localization_track', 'AMCL', RUN + 'python tools/eval_localization --scenario track --seeds 3 --result',
          long=True),
    Entry('eval_localization_kidnap', 'AMCL',
          RUN + 'python tools/eval_localization --scenario kidnap --seeds 10 --speed 2.0 --spread-starts --laps 0.5 '
          '--kidnap-after 6 --result', long=True),
    Entry('eval_global_localization', 'AMCL',
          RUN + 'python tools/eval_global_localization --run --places 58 --seeds 3 --result', long=True),
    Entry('amcl_ablation', 'AMCL', 'make eval-amcl', long=True),
    Entry('eval_amcl_recovery', 'AMCL', RUN + 'python tools/eval_amcl_recovery --seeds 10 --result', long=True),
    Entry('bench_replay', 'AMCL on real logs', RUN + 'python benchmarks/bench_replay.py'),
    Entry('bench_planning', 'Planning', RUN + 'python benchmarks/bench_planning.py'),
    Entry('bench_tracks', 'Planning', RUN + 'python benchmarks/bench_tracks.py'),
    Entry('eval_laps', 'Planning', RUN + 'python tools/eval_laps --result', long=True),
    Entry('bench_slam', 'SLAM', RUN + 'python benchmarks/bench_slam.py'),
    Entry('bench_slam_loop', 'SLAM', RUN + 'python benchmarks/bench_slam_loop.py'),
    Entry('bench_slam_wide', 'SLAM', RUN + 'python benchmarks/bench_slam_wide.py'),
    Entry('slam_offline_lap', 'SLAM', RUN + 'python tools/slam_offline lap --result', long=True),
    Entry('slam_offline_intel', 'SLAM', RUN + 'python tools/slam_offline intel --result', long=True),
    Entry('slam_benchmark', 'SLAM', RUN + 'python tools/slam_benchmark all', long=True),
    Entry('bench_ground_detection', 'Ground detection', RUN + 'python benchmarks/bench_ground_detection.py'),
    Entry('eval_ground_detection', 'Ground detection', RUN + 'python tools/eval_ground_detection --result', long=True),
    Entry('bench_depth_camera', 'Depth camera and ground map', RUN + 'python benchmarks/bench_depth_camera.py'),
    Entry('eval_ground_map', 'Depth camera and ground map', RUN + 'python tools/eval_ground_map --result', long=True),
    Entry('bench_nodes', 'Nodes', RUN + 'python benchmarks/bench_nodes.py'),
    Entry('soak', 'Soak', 'make soak LAPS=20', long=True),
    Entry('fault_drill', 'Faults', RUN + 'python tools/fault_drill --result', long=True),
)

BY_NAME = {e.name: e for e in ENTRIES}
