"""Benchmark and evaluation results: one small JSON file per benchmark, each figure with its target and anchor.

A result is written to `benchmarks/results/<name>.json` (tracked in git, so the history of a figure is the file's
history) and docs/BENCHMARKS.md is rendered from those files (tools/render_benchmarks). Format, version 1:

    {"format": 1,
     "name": "bench_amcl",                          # the file's stem
     "command": "tools/in_workspace python benchmarks/bench_amcl.py",
     "commit": "<git rev-parse HEAD>[+dirty]",      # +dirty: tracked files differed from HEAD
     "date": "2026-12-22T10:11:12+00:00",           # ISO 8601, UTC
     "cpu": "AMD EPYC", "cores": 2,                 # /proc/cpuinfo's model name, os.cpu_count()
     "load": [8.1, 6.9, 6.6],                       # os.getloadavg() when the result was written
     "python": "3.11.2", "numpy": "1.24.2",
     "metrics": [{"component": "AMCL",              # the table the row goes to
                  "metric": "full update, 2000 particles x 60 beams",
                  "value": 351.2,                   # a finite number, or null when there is none (never converged)
                  "unit": "updates/s",
                  "target": ">= 100",               # optional: '<=', '>=', '<', '>' or '==' and a number
                  "anchor": {"name": "ROS amcl (C++)", "value": 1.7},   # optional: the reference system's figure
                  "note": ""}],                     # optional, one line
     "tables": [{"title": "place by place",        # optional: detail tables rendered under the component's
                 "component": "AMCL",               # metrics, each cell a string
                 "columns": ["place", "d*"], "rows": [["1", "0.15 m"]]}]}

Only the standard library and numpy: no ROS.
"""
import datetime
import json
import math
import numbers
import os
import platform
import re
import subprocess
import tempfile

FORMAT = 1
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
RESULTS_DIR = os.path.join(ROOT, 'benchmarks', 'results')
# Paths the results themselves change: left out of the +dirty test so that a run of several benchmarks stays clean.
GENERATED = ('benchmarks/results', 'docs/BENCHMARKS.md')
_TARGET = re.compile(r'^\s*(<=|>=|<|>|==)\s*([-+0-9.eE]+)\s*$')
_OPS = {'<=': lambda v, t: v <= t, '>=': lambda v, t: v >= t, '<': lambda v, t: v < t, '>': lambda v, t: v > t,
        '==': lambda v, t: v == t}
_KEYS = ('component', 'metric', 'value', 'unit', 'target', 'anchor', 'note')


def parse_target(target):
    """(operator, number) of a target such as '<= 0.03'; ValueError when it is not of that form."""
    m = _TARGET.match(str(target))
    if not m:
        raise ValueError(f"target {target!r}: expected an operator (<=, >=, <, >, ==) and a number, e.g. '<= 0.03'")
    return m.group(1), float(m.group(2))


def meets_target(row):
    """True / False whether the row's value meets its target; None when the row has no target.

    A row without a value (null: nothing converged, nothing measured) misses its target."""
    if not row.get('target'):
        return None
    op, bound = parse_target(row['target'])
    value = row.get('value')
    return value is not None and bool(_OPS[op](float(value), bound))


def metric(component, name, value, unit, target=None, anchor=None, note=''):
    """One checked metric row. anchor: None or (reference name, its figure), the figure a number or a text."""
    row = {'component': str(component), 'metric': str(name), 'value': value, 'unit': str(unit)}
    if target:
        row['target'] = str(target)
    if anchor:
        row['anchor'] = {'name': str(anchor[0]), 'value': anchor[1]}
    if note:
        row['note'] = str(note)
    check_metric(row)
    return row


def check_metric(row, where='metric'):
    """ValueError naming the field when `row` is not a valid metric row; numpy scalars become Python numbers."""
    if not isinstance(row, dict):
        raise ValueError(f'{where}: a metric row is a JSON object, got {type(row).__name__}')
    unknown = set(row) - set(_KEYS)
    if unknown:
        raise ValueError(f'{where}: unknown field(s) {sorted(unknown)}; known: {list(_KEYS)}')
    for key in ('component', 'metric', 'unit'):
        if not isinstance(row.get(key), str) or (key != 'unit' and not row[key]):
            raise ValueError(f'{where}: field {key!r} must be a{" non-empty" if key != "unit" else ""} string')
    value = row.get('value', 'missing')
    if value is not None:
        if isinstance(value, bool) or not hasattr(value, '__float__'):
            raise ValueError(f'{where} {row["metric"]!r}: value {value!r} is not a number (or null)')
        if not math.isfinite(float(value)):
            raise ValueError(f'{where} {row["metric"]!r}: value {value!r} is not finite (use null for none)')
        # six significant digits: more than any of these measurements resolves, and small files
        row['value'] = int(value) if isinstance(value, numbers.Integral) else float(f'{float(value):.6g}')
    if row.get('target') is not None:
        parse_target(row['target'])
    anchor = row.get('anchor')
    if anchor is not None and (not isinstance(anchor, dict) or set(anchor) != {'name', 'value'}):
        raise ValueError(f'{where} {row["metric"]!r}: anchor must be {{"name": ..., "value": ...}}, got {anchor!r}')
    return row


def check_table(table, where='table'):
    """ValueError naming the field when `table` is not a valid detail table; returns it with string cells."""
    if not isinstance(table, dict) or set(table) != {'title', 'component', 'columns', 'rows'}:
        raise ValueError(f'{where}: a table is {{"title", "component", "columns", "rows"}}, got {table!r:.80}')
    for key in ('title', 'component'):
        if not isinstance(table[key], str) or not table[key]:
            raise ValueError(f'{where}: field {key!r} must be a non-empty string')
    columns = table['columns']
    if not isinstance(columns, list) or not columns:
        raise ValueError(f'{where} {table["title"]!r}: columns must be a non-empty list')
    rows = table['rows']
    if not isinstance(rows, list) or any(not isinstance(r, list) or len(r) != len(columns) for r in rows):
        raise ValueError(f'{where} {table["title"]!r}: every row must be a list of {len(columns)} cells')
    return {'title': table['title'], 'component': table['component'], 'columns': [str(c) for c in columns],
            'rows': [[str(c) for c in r] for r in rows]}


def _git(*args):
    return subprocess.run(['git', '-C', ROOT] + list(args), capture_output=True, text=True, timeout=30)


def current_commit():
    """HEAD's hash, with '+dirty' when tracked files (other than the results and the rendered doc) differ."""
    head = _git('rev-parse', 'HEAD')
    if head.returncode != 0:
        return 'unknown'
    excludes = [f':(exclude){p}' for p in GENERATED]
    status = _git('status', '--porcelain', '--untracked-files=no', '--', '.', *excludes)
    return head.stdout.strip() + ('+dirty' if status.stdout.strip() else '')


def cpu_model():
    """The first 'model name' of /proc/cpuinfo (platform.processor() elsewhere)."""
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as f:
            for line in f:
                if line.startswith('model name'):
                    return line.split(':', 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or 'unknown'


def machine():
    """The run's context: commit, date (ISO, UTC), CPU model and count, load average, Python and numpy versions."""
    import numpy
    return {'commit': current_commit(),
            'date': datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat(),
            'cpu': cpu_model(), 'cores': os.cpu_count(),
            'load': [round(x, 2) for x in os.getloadavg()],
            'python': platform.python_version(), 'numpy': numpy.__version__}


def write_result(name, metrics, command, path=None, tables=None):
    """Write the result `name` (rows from `metric`) atomically; returns its path.

    path: default benchmarks/results/<name>.json. command: how to reproduce it (a string or an argv list).
    tables: optional detail tables (see the module doc)."""
    if not re.match(r'^[A-Za-z0-9_.-]+$', name or ''):
        raise ValueError(f'result name {name!r}: letters, digits, _ . - only (it names the file)')
    if not isinstance(command, str):
        command = ' '.join(str(c) for c in command)
    rows = [check_metric(dict(r), f'{name} metric {i}') for i, r in enumerate(metrics)]
    if not rows:
        raise ValueError(f'result {name!r}: no metrics')
    result = dict({'format': FORMAT, 'name': name, 'command': command}, **machine(), metrics=rows)
    if tables:
        result['tables'] = [check_table(t, f'{name} table {i}') for i, t in enumerate(tables)]
    path = os.fspath(path) if path else os.path.join(RESULTS_DIR, f'{name}.json')
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f'.{name}.', suffix='.tmp', dir=folder)
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as f:
            json.dump(result, f, indent=1)
            f.write('\n')
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def read_result(path):
    """One result file, checked; ValueError naming the file and the field when it is malformed."""
    try:
        with open(path, encoding='utf-8') as f:
            result = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f'{path}: cannot read a result: {e}') from e
    if not isinstance(result, dict):
        raise ValueError(f'{path}: a result is a JSON object')
    if result.get('format') != FORMAT:
        raise ValueError(f'{path}: format {result.get("format")!r}, expected {FORMAT}')
    for key in ('name', 'command', 'commit', 'date', 'cpu'):
        if not isinstance(result.get(key), str) or not result[key]:
            raise ValueError(f'{path}: field {key!r} must be a non-empty string')
    load = result.get('load')
    if not (isinstance(load, list) and len(load) == 3 and all(isinstance(x, (int, float)) for x in load)):
        raise ValueError(f'{path}: field "load" must be the three load averages')
    try:
        datetime.datetime.fromisoformat(result['date'])
    except ValueError as e:
        raise ValueError(f'{path}: field "date" is not ISO 8601: {result["date"]!r}') from e
    metrics = result.get('metrics')
    if not isinstance(metrics, list) or not metrics:
        raise ValueError(f'{path}: field "metrics" must be a non-empty list')
    for i, row in enumerate(metrics):
        check_metric(row, f'{path} metric {i}')
    tables = result.get('tables', [])
    if not isinstance(tables, list):
        raise ValueError(f'{path}: field "tables" must be a list')
    result['tables'] = [check_table(t, f'{path} table {i}') for i, t in enumerate(tables)]
    return result


def load_results(folder=RESULTS_DIR):
    """{name: result} of every *.json in `folder` (checked by read_result); {} when the folder is absent."""
    if not os.path.isdir(folder):
        return {}
    out = {}
    for entry in sorted(os.listdir(folder)):
        if entry.endswith('.json'):
            path = os.path.join(folder, entry)
            result = read_result(path)
            if result['name'] != entry[:-len('.json')]:
                raise ValueError(f'{path}: names the result {result["name"]!r}; the file is named for its result')
            out[result['name']] = result
    return out


def command_line(argv=None):
    """The command that reproduces this process: 'tools/in_workspace python <script relative to the repo> args'."""
    import shlex
    import sys
    argv = list(sys.argv if argv is None else argv)
    script = os.path.realpath(argv[0])
    if script.startswith(ROOT + os.sep):
        script = os.path.relpath(script, ROOT)
    return 'tools/in_workspace python ' + shlex.join([script] + argv[1:])


def add_result_argument(parser, name):
    """`--result [PATH]` on an evaluation tool: write the result `name` (to PATH, default benchmarks/results/)."""
    parser.add_argument('--result', nargs='?', const='', default=None, metavar='PATH',
                        help=f'also write the result {name} (project4.evaluation.results) to PATH, default '
                             f'benchmarks/results/{name}.json')


def write_requested(args, name, metrics, argv=None, tables=None):
    """Write the result when the tool was given --result; returns the path or None."""
    if getattr(args, 'result', None) is None:
        return None
    path = write_result(name, metrics, command_line(argv), args.result or None, tables=tables)
    print(f'result {os.path.relpath(path)}')
    return path
