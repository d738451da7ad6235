"""docs/BENCHMARKS.md rendered from the results in benchmarks/results/ (project4.evaluation.results).

One table per component (benchmark_registry.COMPONENTS order): metric | target | anchor | now | measured |
command, then when each long evaluation last ran, then one line per figure that misses its target. An expected
result (benchmark_registry.ENTRIES) without a file gets a "not run yet" row. The text depends on the results
alone, so a test can check that the committed document is current.
"""
import textwrap

from project4.evaluation.benchmark_registry import BY_NAME, COMPONENTS, ENTRIES
from project4.evaluation.results import meets_target

INTRO = """\
# Benchmarks

What project4's components achieve, against the issues' targets and the figure of the ROS package each stands in
for where one exists (the anchor: ROS amcl, CSM's laser_scan_matcher, slam_gmapping) on the same kind of run.
Every figure is generated: `make bench` and the `--result` evaluations (commands below) write
benchmarks/results/<name>.json (figures, command, commit, date, CPU, load average), `tools/render_benchmarks`
writes this file from them, and test/test_benchmarks_doc.py checks it is current; history is in git. Speeds are
process CPU time on one core unless a metric says wall time; "measured" gives the shared 2-core machine's load.
"""


def fmt(value):
    """A figure as text: integers whole, large values to the unit, others to four significant digits."""
    if value is None:
        return 'none'
    if isinstance(value, int):
        return str(value)
    if abs(value) >= 100:
        return f'{value:.0f}'
    return f'{value:.4g}'


def _with_unit(text, unit):
    return f'{text} {unit}' if unit and text != 'none' else text


def _cell(text):
    return str(text).replace('|', '\\|').replace('\n', ' ')


def measured(result):
    """'date, commit, CPU, load': when and where a result was measured."""
    commit = result['commit']
    short = commit[:7] + ('+dirty' if commit.endswith('+dirty') else '')
    return f'{result["date"][:10]}, {short}, {result["cpu"]}, load {result["load"][0]:.1f}'


def _target(row):
    if not row.get('target'):
        return ''
    return _with_unit(row['target'], row['unit'])


def _anchor(row):
    anchor = row.get('anchor')
    if not anchor:
        return ''
    value = fmt(anchor['value']) if isinstance(anchor['value'], (int, float)) else str(anchor['value'])
    return f'{_with_unit(value, row["unit"])} ({anchor["name"]})'


def _now(row):
    text = _with_unit(fmt(row.get('value')), row['unit'])
    if meets_target(row) is False:
        text += ' (misses)'
    if row.get('note'):
        text += f'; {row["note"]}'
    return text


def _order(results):
    """Result names: the registry's order first, then the others alphabetically."""
    known = [e.name for e in ENTRIES if e.name in results]
    return known + sorted(n for n in results if n not in BY_NAME)


def render(results):
    """The document's text from {name: result} (results.load_results)."""
    by_component = {}
    for name in _order(results):
        result = results[name]
        for row in result['metrics']:
            by_component.setdefault(row['component'], []).append((result, row))
    for entry in ENTRIES:
        if entry.name not in results:
            by_component.setdefault(entry.component, []).append((entry, None))
    components = [c for c in COMPONENTS if c in by_component] + sorted(c for c in by_component if c not in COMPONENTS)
    lines = [INTRO]
    for component in components:
        lines += [f'## {component}', '', '| metric | target | anchor | now | measured | command |', '|---|---|---|---|---|---|']
        for source, row in by_component[component]:
            if row is None:
                lines.append(f'| {source.name} | | | not run yet | | `{source.command}` |')
            else:
                lines.append('| ' + ' | '.join(_cell(x) for x in (row['metric'], _target(row), _anchor(row), _now(row),
                                                                    measured(source))) + f' | `{source["command"]}` |')
        lines.append('')
        for name in _order(results):
            for table in results[name].get('tables', []):
                if table['component'] == component:
                    lines += [f'{table["title"]} ({results[name]["name"]}, {results[name]["date"][:10]}):', '',
                              '| ' + ' | '.join(_cell(c) for c in table['columns']) + ' |',
                              '|' + '---|' * len(table['columns'])]
                    lines += ['| ' + ' | '.join(_cell(c) for c in row) + ' |' for row in table['rows']]
                    lines.append('')
    runs = []
    for entry in ENTRIES:
        if entry.long:
            when = results[entry.name]['date'][:10] if entry.name in results else 'not run yet'
            runs.append(f'{entry.name} ({when})')
    lines += ['## Long evaluations', '', textwrap.fill('Outside `make bench` (real nodes, whole logs, many seeds; their '
                                                      'commands are in the tables above), last ran: '
                                                      + ', '.join(runs) + '.', 116)]
    lines += ['', '## Known gaps', '']
    gaps = [(c, s, r) for c in components for s, r in by_component[c] if r is not None and meets_target(r) is False]
    for component, result, row in gaps:
        lines.append(f'- {component}: {row["metric"]}: {_with_unit(fmt(row.get("value")), row["unit"])}, target '
                     f'{_target(row)} ({result["name"]}, {result["date"][:10]})')
    if not gaps:
        lines.append('None: every figure that has a target meets it.')
    missing = [e.name for e in ENTRIES if e.name not in results]
    if missing:
        lines += ['', f'Not run yet, so not judged: {", ".join(missing)}.']
    return '\n'.join(lines) + '\n'
