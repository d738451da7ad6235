"""docs/BENCHMARKS.md is what tools/render_benchmarks writes from benchmarks/results/, and every result parses."""
import os

import pytest

from project4.evaluation.benchmark_registry import BY_NAME, COMPONENTS, ENTRIES
from project4.evaluation.benchmarks_doc import render
from project4.evaluation.results import RESULTS_DIR, ROOT, load_results, metric, write_result


def test_every_result_parses_and_has_a_known_component():
    for name, result in load_results(RESULTS_DIR).items():
        for row in result['metrics']:
            assert row['component'] in COMPONENTS, f'{name}: component {row["component"]!r} not in COMPONENTS'


def test_document_is_rendered_from_the_results():
    with open(os.path.join(ROOT, 'docs', 'BENCHMARKS.md'), encoding='utf-8') as f:
        text = f.read()
    if text != render(load_results(RESULTS_DIR)):
        pytest.fail('docs/BENCHMARKS.md differs from what tools/render_benchmarks writes from benchmarks/results/: '
                    'run tools/in_workspace tools/render_benchmarks')
    assert text.count("\n") < 300   # one screenful per component, the place tables included


def test_every_benchmark_is_registered():
    benches = {f[:-3] for f in os.listdir(os.path.join(ROOT, 'benchmarks')) if f.startswith('bench_') and f.endswith('.py')}
    assert benches <= set(BY_NAME), f'benchmarks without a registry entry: {sorted(benches - set(BY_NAME))}'
    assert {e.component for e in ENTRIES} <= set(COMPONENTS)


def test_missing_results_and_missed_targets_are_shown(tmp_path):
    write_result('bench_amcl', [metric('AMCL', 'update rate', 80.0, 'updates/s', target='>= 100')], 'cmd',
                 tmp_path / 'bench_amcl.json')
    text = render(load_results(tmp_path))
    assert '| eval_amcl_recovery | | | not run yet |' in text
    assert '80 updates/s (misses)' in text
    gaps = text.split('## Known gaps')[1]
    assert 'AMCL: update rate: 80 updates/s, target >= 100 updates/s' in gaps
