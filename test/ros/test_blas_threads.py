"""The nodes run numpy's BLAS on one thread (project4/ros/__init__.py).

An idle OpenBLAS worker thread spins between small matrix products: with it, the scan matcher node used a
whole core of the two. Checked in a fresh interpreter, as a node starts: import the node module, then count
the process's threads (OpenBLAS starts its workers when numpy is imported).
"""
import glob
import os
import subprocess
import sys

import pytest

SCRIPTS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), 'scripts')

PROBE = ("import os, {module}, numpy; "
         "print(os.environ.get('OPENBLAS_NUM_THREADS'), len(os.listdir('/proc/self/task')))")


def probe(module, env_extra=None):
    env = {k: v for k, v in os.environ.items() if k not in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS',
                                                           'MKL_NUM_THREADS')}
    env.update(env_extra or {})
    out = subprocess.run([sys.executable, '-c', PROBE.format(module=module)], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout.split()
    return out[0], int(out[1])


@pytest.mark.skipif(not os.path.isdir('/proc/self/task'), reason='needs /proc')
@pytest.mark.parametrize('module', ['project4.ros.scan_matcher_node', 'project4.ros.amcl_node'])
def test_node_modules_keep_numpy_on_one_thread(module):
    pytest.importorskip('rospy')
    value, threads = probe(module)
    assert value == '1'
    assert threads == 1


@pytest.mark.parametrize('script', sorted(glob.glob(os.path.join(SCRIPTS, '*'))), ids=os.path.basename)
def test_every_node_entry_imports_project4_ros_first(script):
    """Nothing before the node module's import may load numpy (rospy does, through genpy)."""
    with open(script, encoding='utf-8') as f:
        imports = [line for line in f if line.startswith(('import ', 'from '))]
    assert imports and imports[0].startswith('from project4.ros.'), imports[:1]


@pytest.mark.skipif(not os.path.isdir('/proc/self/task'), reason='needs /proc')
def test_a_users_setting_is_kept():
    value, _ = probe('project4.ros', {'OPENBLAS_NUM_THREADS': '2'})
    assert value == '2'
