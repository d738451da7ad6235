"""The fault drill's table and its scoring (tools/fault_drill): one fault injected per lap, at a random moment.

Each fault names what must happen (issue 23's table); a run is scored from what was recorded: the ground truth
(t, x, y, theta), AMCL's poses, the main node's drive commands (t, speed), the fault's window [t_fault, t_clear]
(sim time), the main node's result, the collision count and whether every node of the stack still answered at
the end. Only numpy: no ROS.
"""
from dataclasses import dataclass

import numpy as np

STOP_SPEED = 0.05        # [m/s] below: the car stands
BRAKE_MARGIN = 0.5       # [m] beyond v * reaction + v^2 / (2 a_decel) in a stop within the braking distance
REACTION_SLACK = 0.15   # [s] after the node's timeout, its commands are stops
AMCL_TOL = 0.3           # [m] AMCL's position error that counts as tracking (after the fault)
NODES = ('/simulator', '/map_server', '/laser_scan_matcher', '/amcl', '/slam_main')


@dataclass(frozen=True)
class Fault:
    """One row of the drill: its name, what is done to the stack, and what must happen."""

    name: str
    fault: str
    must: str
    must_stop: bool = False        # the car must stop within its braking distance (after `reaction` s)
    reaction: str = ''             # the MainConfig field giving the time before the stop starts


FAULTS = (
    Fault('amcl_killed', 'amcl killed (SIGKILL); the launch file respawns it',
          'amcl starts again from its saved pose (first pose within 0.3 m); the main node brakes while no pose '
          'comes and resumes; the lap completes with 0 collisions', must_stop=True, reaction='pose_timeout'),
    Fault('lidar_silent', 'lidar silent for 1 s',
          'the main node stops within its braking distance, then resumes once scans return; amcl does not '
          'diverge', must_stop=True, reaction='scan_timeout'),
    Fault('nan_burst', 'a burst of NaN / inf scans (20 scans, beside the real ones)',
          'warned and skipped; nothing dies'),
    Fault('resized_scan', 'scans of another size (20 scans of half the beams)', 'warned and skipped; nothing dies'),
    Fault('future_scan', 'scans stamped 5 s in the future (20 scans)', 'warned and skipped; nothing dies'),
    Fault('past_scan', 'scans stamped 5 s in the past (20 scans)', 'warned and skipped; nothing dies'),
    Fault('drive_flood', 'the drive topic flooded with out-of-limit commands from another publisher at 1 kHz for 2 s',
          "the simulator clamps to the car's limits and stays real-time; the main node's commands still drive"),
)
BY_NAME = {f.name: f for f in FAULTS}


def _speeds(truth):
    """(t (N-1,), speed (N-1,) [m/s]) of the ground truth (t, x, y, theta) rows."""
    dt = np.diff(truth[:, 0])
    ds = np.hypot(*np.diff(truth[:, 1:3], axis=0).T)
    ok = dt > 0
    return truth[1:, 0][ok], ds[ok] / dt[ok]


def amcl_errors(truth, amcl, t_from):
    """(M,) position errors [m] of AMCL's poses stamped at or after t_from against the ground truth interpolated
    at their stamps (poses outside the truth's time span are left out)."""
    late = amcl[amcl[:, 0] >= t_from]
    if len(late) == 0 or len(truth) < 2:
        return np.zeros(0)
    late = late[(late[:, 0] >= truth[0, 0]) & (late[:, 0] <= truth[-1, 0])]
    x = np.interp(late[:, 0], truth[:, 0], truth[:, 1])
    y = np.interp(late[:, 0], truth[:, 0], truth[:, 2])
    return np.hypot(late[:, 1] - x, late[:, 2] - y)


def score_run(fault, truth, amcl, commands, t_fault, t_clear, result, collisions, alive, laps, reaction_s,
              a_decel, extra=None):
    """The row of one run (dict): what the car did, the time to recover and whether the line is met.

    truth, amcl: (N, 4) (t, x, y, theta); commands: (K, 2) (t, speed) of the main node's commands; t_fault,
    t_clear [s]: the fault's start and its end (the respawned amcl's first pose, the scans back, the last bad
    message); result: the main node's result dict (None: did not finish); alive: {node: answered at the end};
    reaction_s [s]: the main node's timeout before it brakes (must_stop faults); a_decel [m/s^2]; extra: the
    fault's own checks {name: (value, ok)}.
    """
    t_speed, speed = _speeds(truth)
    v0 = float(np.interp(t_fault, t_speed, speed)) if len(speed) else 0.0
    window = (t_speed >= t_fault) & (t_speed <= t_clear + 1.0)
    standing = window & (speed < STOP_SPEED)
    stopped = bool(standing.any())
    t_stop = float(t_speed[standing][0]) if stopped else None
    # travel from the fault to the stop, or to the fault's end when it cleared before the car stood
    t_to = t_stop if stopped else t_clear
    seg = (truth[1:, 0] > t_fault) & (truth[1:, 0] <= t_to)
    stop_distance = float(np.hypot(*np.diff(truth[:, 1:3], axis=0)[seg].T).sum())
    brake_limit = v0 * reaction_s + v0 * v0 / (2.0 * a_decel) + BRAKE_MARGIN
    # braking: every command from the node's timeout (+ two control periods) until the fault cleared is a stop
    late = (commands[:, 0] > t_fault + reaction_s + REACTION_SLACK) & (commands[:, 0] < t_clear) \
        if len(commands) else np.zeros(0, bool)
    braked = bool(np.all(commands[late, 1] == 0.0)) if len(commands) else False
    # recovered: the first moving command after the fault cleared (after the stop, when it stopped)
    after = commands[(commands[:, 0] >= max(t_clear, t_stop or t_clear)) & (commands[:, 1] > 0.0)] \
        if len(commands) else np.zeros((0, 2))
    recover_s = float(after[0, 0] - t_clear) if len(after) else None
    errors = amcl_errors(truth, amcl, t_fault)
    max_err = float(errors.max()) if len(errors) else None
    lap = bool(result is not None and not result.get('error') and result.get('laps_completed', 0) >= laps)
    checks = {'lap completed': lap, '0 collisions': collisions == 0, 'nothing died': all(alive.values()),
              'amcl tracking': max_err is not None and max_err < AMCL_TOL}
    if fault.must_stop:
        checks['braked while it lasted'] = braked
        checks['within the braking distance'] = stop_distance <= brake_limit
        checks['resumed'] = recover_s is not None
    for name, (_, ok) in (extra or {}).items():
        checks[name] = bool(ok)
    if stopped:
        did = f'stopped {stop_distance:.2f} m after the fault (from {v0:.2f} m/s; limit {brake_limit:.2f} m)'
        did += f', drove on {recover_s:.2f} s after it cleared' if recover_s is not None else ', never drove on'
    elif fault.must_stop and int(late.sum()):
        did = (f'braked from {v0:.2f} m/s ({stop_distance:.2f} m until the fault cleared after '
               f'{t_clear - t_fault:.2f} s), drove on')
    else:
        did = f'drove on at {v0:.2f} m/s without stopping (the fault lasted {t_clear - t_fault:.2f} s)'
    return {
        'fault': fault.name, 'what': fault.fault, 'must': fault.must, 'did': did,
        'speed_at_fault_mps': round(v0, 3), 'stopped': stopped,
        'stop_distance_m': round(stop_distance, 3), 'braked': braked,
        'brake_limit_m': round(brake_limit, 3), 'recover_s': None if recover_s is None else round(recover_s, 3),
        'fault_s': round(t_clear - t_fault, 3), 'amcl_max_err_m': None if max_err is None else round(max_err, 3),
        'collisions': int(collisions), 'lap_completed': lap, 'alive': dict(alive),
        'extra': {k: v for k, (v, _) in (extra or {}).items()},
        'checks': checks, 'met': all(checks.values()), 'main_node': result,
    }
