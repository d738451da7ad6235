"""Scoring a fault drill run (project4.evaluation.fault_drill.score_run) on synthetic records."""
import numpy as np

from project4.evaluation.fault_drill import BY_NAME, FAULTS, NODES, score_run

ALIVE = {n: True for n in NODES}
RESULT = {'error': '', 'laps_completed': 1}


def braking_run(v0=3.0, a=4.0, t_fault=5.0, reaction=0.5, t_clear=7.0, dt=0.02):
    """Ground truth along x: v0 until t_fault + reaction, braking at a to a stop, standing until t_clear + 0.5,
    then driving again; commands 0 from the stop until then. Returns (truth (N, 4), commands (K, 2))."""
    t = np.arange(0.0, 12.0, dt)
    t_brake = t_fault + reaction
    t_stop = t_brake + v0 / a
    t_go = t_clear + 0.5
    v = np.where(t < t_brake, v0, np.clip(v0 - a * (t - t_brake), 0.0, None))
    v = np.where(t >= t_go, 1.0, v)
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * dt)])
    truth = np.column_stack([t, x, np.zeros_like(t), np.zeros_like(t)])
    speed_cmd = np.where((t >= t_brake) & (t < t_go), 0.0, v0)
    return truth, np.column_stack([t, speed_cmd]), t_stop, t_go


def test_a_stop_within_the_braking_distance_and_a_resume_meet_the_line():
    truth, commands, t_stop, t_go = braking_run()
    row = score_run(BY_NAME['lidar_silent'], truth, truth.copy(), commands, 5.0, 7.0, RESULT, 0, ALIVE, 1, 0.5, 4.0)
    assert row['met'], row['checks']
    assert row['stopped']
    expected = 3.0 * 0.5 + 3.0 ** 2 / (2 * 4.0)            # reaction distance + braking distance
    assert abs(row['stop_distance_m'] - expected) < 0.1
    assert abs(row['recover_s'] - (t_go - 7.0)) < 0.05
    assert row['amcl_max_err_m'] == 0.0


def test_each_broken_promise_fails_its_check():
    truth, commands, _, _ = braking_run()
    fault = BY_NAME['lidar_silent']
    late = braking_run(reaction=1.5)                 # stops a metre further than the node's timeout allows
    row = score_run(fault, late[0], late[0].copy(), late[1], 5.0, 7.0, RESULT, 0, ALIVE, 1, 0.5, 4.0)
    assert not row['checks']['within the braking distance'] and not row['checks']['braked while it lasted']
    assert not row['met']
    off = truth.copy()
    off[:, 1] += 0.5                                 # AMCL half a metre off
    assert not score_run(fault, truth, off, commands, 5.0, 7.0, RESULT, 0, ALIVE, 1, 0.5, 4.0)['checks'][
        'amcl tracking']
    dead = dict(ALIVE, **{'/amcl': False})
    checks = score_run(fault, truth, truth, commands, 5.0, 7.0, None, 1, dead, 1, 0.5, 4.0)['checks']
    assert not checks['nothing died'] and not checks['lap completed'] and not checks['0 collisions']
    extra = score_run(BY_NAME['drive_flood'], truth, truth, commands, 5.0, 7.0, RESULT, 0, ALIVE, 1, 0.0, 4.0,
                      {'real-time factor meanwhile': (0.5, False)})
    assert not extra['met'] and extra['extra'] == {'real-time factor meanwhile': 0.5}


def test_an_outage_shorter_than_the_braking_needs_braking_only_while_it_lasts():
    """amcl back 0.8 s after its timeout: the car braked meanwhile but had not stopped yet."""
    truth, commands, _, _ = braking_run(t_clear=6.3)
    row = score_run(BY_NAME['amcl_killed'], truth, truth, commands, 5.0, 6.3, RESULT, 0, ALIVE, 1, 0.5, 4.0)
    assert row['braked'] and row['checks']['within the braking distance'] and row['met'], row['checks']


def test_a_fault_the_car_drives_through_needs_no_stop():
    t = np.arange(0.0, 10.0, 0.02)
    truth = np.column_stack([t, 3.0 * t, np.zeros_like(t), np.zeros_like(t)])
    commands = np.column_stack([t, np.full_like(t, 3.0)])
    row = score_run(BY_NAME['nan_burst'], truth, truth, commands, 5.0, 5.5, RESULT, 0, ALIVE, 1, 0.0, 4.0)
    assert row['met'] and not row['stopped'] and 'without stopping' in row['did']
    assert {f.name for f in FAULTS} >= {'amcl_killed', 'lidar_silent', 'drive_flood'}
