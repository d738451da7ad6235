"""Benchmark results: the writer's file holds the figures, targets, anchors and the run's context; bad rows are refused."""
import json

import numpy as np
import pytest

from project4.evaluation.results import (load_results, meets_target, metric, parse_target, read_result,
                                         write_result)


def test_written_result_reads_back_with_its_context(tmp_path):
    rows = [metric('AMCL', 'update rate', np.float64(351.234567891), 'updates/s', target='>= 100',
                   anchor=('ROS amcl', 1.7), note='one core'),
            metric('AMCL', 'converged after', None, 's')]
    path = write_result('bench_x', rows, ['tools/in_workspace', 'python', 'benchmarks/bench_x.py'],
                        tmp_path / 'bench_x.json')
    result = read_result(path)
    assert result['name'] == 'bench_x' and result['command'] == 'tools/in_workspace python benchmarks/bench_x.py'
    assert len(result['load']) == 3 and result['cpu'] and result['commit'] and result['date'][:2] == '20'
    assert result['metrics'][0]['value'] == pytest.approx(351.235, abs=1e-3)
    assert result['metrics'][0]['anchor'] == {'name': 'ROS amcl', 'value': 1.7}
    assert result['metrics'][1]['value'] is None
    assert list(load_results(tmp_path)) == ['bench_x']
    assert not list(tmp_path.glob('*.tmp'))


@pytest.mark.parametrize('value, target, met', [(0.02, '<= 0.03', True), (0.04, '<= 0.03', False),
                                                (100, '>= 100', True), (99.9, '>=100', False),
                                                (None, '<= 1', False), (5.0, None, None)])
def test_meets_target(value, target, met):
    assert meets_target(metric('C', 'm', value, '', target=target)) is met


@pytest.mark.parametrize('bad, field', [({'value': 'fast'}, 'value'), ({'value': float('nan')}, 'finite'),
                                        ({'target': 'about 3'}, 'target'), ({'anchor': [1.7]}, 'anchor'),
                                        ({'colour': 'red'}, 'unknown'), ({'component': ''}, 'component')])
def test_bad_rows_are_refused_naming_the_field(bad, field):
    row = dict({'component': 'C', 'metric': 'm', 'value': 1.0, 'unit': ''}, **bad)
    with pytest.raises(ValueError, match=field):
        write_result('x', [row], 'cmd', '/nonexistent/never-written.json')


def test_broken_files_are_named(tmp_path):
    (tmp_path / 'a.json').write_text('{"format": 1, "name": "a"')
    with pytest.raises(ValueError, match='a.json'):
        load_results(tmp_path)
    good = read_result(write_result('b', [metric('C', 'm', 1, '')], 'cmd', tmp_path / 'b.json'))
    good['name'] = 'c'
    (tmp_path / 'a.json').write_text(json.dumps(good))
    with pytest.raises(ValueError, match='named for its result'):
        load_results(tmp_path)


def test_parse_target():
    assert parse_target('<= 0.03') == ('<=', 0.03)
    with pytest.raises(ValueError):
        parse_target('=> 3')


def test_a_detail_table_reads_back_and_renders_under_its_component(tmp_path):
    from project4.evaluation.benchmarks_doc import render
    table = {'title': 'place by place', 'component': 'AMCL', 'columns': ['place', 'd*'],
             'rows': [[1, '0.15'], ['2', 'never']]}
    path = write_result('eval_x', [metric('AMCL', 'share', 96.0, '%', target='>= 95')], 'cmd',
                        tmp_path / 'eval_x.json', tables=[table])
    result = read_result(path)
    assert result['tables'][0]['rows'] == [['1', '0.15'], ['2', 'never']]
    text = render({'eval_x': result})
    section = text[text.index('## AMCL'):]
    assert section.index('| share |') < section.index('place by place (eval_x') < section.index('| 2 | never |')


@pytest.mark.parametrize('bad, field', [({'rows': [['1']]}, 'cells'), ({'title': ''}, 'title'),
                                        ({'colour': 'red'}, 'a table is')])
def test_bad_tables_are_refused(bad, field):
    table = dict({'title': 't', 'component': 'AMCL', 'columns': ['a', 'b'], 'rows': []}, **bad)
    with pytest.raises(ValueError, match=field):
        write_result('x', [metric('C', 'm', 1.0, '')], 'cmd', '/nonexistent/never-written.json', tables=[table])
