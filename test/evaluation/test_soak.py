"""The soak's figures from a many-lap evaluate report."""
import pytest

from project4.evaluation.soak import soak_figures, soak_passes


def _report(lap_times, rmse, rss_by_lap, collisions=0):
    ends, t = [], 0.0
    for lap in lap_times:
        t += lap
        ends.append(t)
    resources = []
    for k, end in enumerate(ends):
        for node, rss in rss_by_lap.items():
            resources.append({'node': node, 'sim_s': end + 0.4, 'rss_mb': rss[k], 'cpu_share': 0.25})
    return {'lap_times_s': lap_times, 'lap_end_times_s': ends, 'lap_loc_rmse_m': rmse, 'collisions': collisions,
            'resources': resources}


def test_a_steady_run_meets_every_target():
    report = _report([30.0, 30.3, 30.1, 29.9], [0.020, 0.021, 0.019, 0.022],
                     {'amcl': [200.0, 210.0, 211.0, 212.0], 'slam_main': [150.0, 151.0, 151.0, 152.0]})
    f = soak_figures(report)
    assert f.laps == 4 and f.collisions == 0
    assert f.spread_pct == pytest.approx(100.0 * 0.4 / 29.9)
    assert f.rmse_ratio == pytest.approx(1.1)
    assert f.memory_growth_pct['amcl'] == pytest.approx(100.0 * 2.0 / 210.0, abs=0.01)   # from lap 2's end
    assert f.worst_node == 'amcl' and f.cpu_share['amcl'] == 0.25
    assert soak_passes(f, 4)


def test_each_target_fails_on_its_own():
    base = dict(lap_times=[30.0, 30.0, 30.0], rmse=[0.02, 0.02, 0.02], rss_by_lap={'amcl': [200.0, 200.0, 200.0]})
    assert soak_passes(soak_figures(_report(**base)), 3)
    assert not soak_passes(soak_figures(_report(**base)), 4)                           # a lap missing
    assert not soak_passes(soak_figures(_report(**base, collisions=1)), 3)
    assert not soak_passes(soak_figures(_report(**{**base, 'lap_times': [30.0, 31.0, 30.0]})), 3)  # 3.3 %
    assert not soak_passes(soak_figures(_report(**{**base, 'rmse': [0.02, 0.02, 0.025]})), 3)     # 1.25x
    leak = soak_figures(_report(**{**base, 'rss_by_lap': {'amcl': [100.0, 200.0, 221.0]}}))
    assert leak.worst_growth_pct == pytest.approx(10.5) and not soak_passes(leak, 3)


def test_a_run_without_samples_is_not_a_pass():
    f = soak_figures({'lap_times_s': [30.0, 30.0, 30.0], 'lap_end_times_s': [30.0, 60.0, 90.0],
                      'lap_loc_rmse_m': [0.02, 0.02, 0.02], 'collisions': 0, 'resources': None})
    assert f.worst_growth_pct is None and not soak_passes(f, 3)
