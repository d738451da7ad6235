"""The map_server command line: a broken map stops it at once with one line naming file, field and value."""
import os
import subprocess
import sys

import pytest

pytest.importorskip('rospy')
pytest.importorskip('nav_msgs.srv')

ROOT = os.path.join(os.path.dirname(__file__), '..', '..')
SCRIPT = os.path.join(ROOT, 'scripts', 'map_server')


def run_map_server(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize('content, words', [
    ('image: m.pgm\nresolution: abc\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n',
     ('m.yaml', 'resolution', 'abc')),
    ('image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\n',
     ('m.yaml', 'free_thresh', 'missing')),
    ('image: gone.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n',
     ('m.yaml', 'image', 'gone.pgm')),
])
def test_broken_yaml_fails_with_one_line(tmp_path, content, words):
    (tmp_path / 'm.pgm').write_bytes(b'P5\n1 1\n255\n\x00')
    (tmp_path / 'm.yaml').write_text(content)
    run = run_map_server(str(tmp_path / 'm.yaml'))
    assert run.returncode == 1
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and 'Traceback' not in run.stderr, run.stderr
    for word in words:
        assert word in lines[0]


def test_missing_file_and_too_many_arguments(tmp_path):
    run = run_map_server(str(tmp_path / 'none.yaml'))
    assert run.returncode == 1 and 'none.yaml' in run.stderr and 'not found' in run.stderr
    run = run_map_server('a.yaml', 'b.yaml')
    assert run.returncode == 1 and 'one map YAML' in run.stderr
