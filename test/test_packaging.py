"""pyproject.toml builds a wheel of the ROS-free library: every library subpackage, not project4.ros, no ROS
requirement, and project4.localization imports from it with rospy unimportable. Offline: the wheel is built
with the environment's setuptools (`pip wheel --no-deps --no-build-isolation`), from a copy of the sources
(setuptools writes build/ and an egg-info next to them)."""
import os
import shutil
import subprocess
import sys
import zipfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LIBRARY = ('maps', 'sim', 'scan_matching', 'localization', 'planning', 'control', 'mapping', 'datasets',
           'evaluation')


@pytest.fixture(scope='module')
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp('wheel')
    build = tmp_path_factory.mktemp('build')
    source = build / 'project4'
    shutil.copytree(os.path.join(ROOT, 'src'), source / 'src', ignore=shutil.ignore_patterns('__pycache__'))
    for name in ('pyproject.toml', 'setup.py', 'README.md', 'package.xml'):
        shutil.copy(os.path.join(ROOT, name), source / name)
    run = subprocess.run([sys.executable, '-m', 'pip', 'wheel', '--no-deps', '--no-build-isolation', '--no-index',
                          '-q', '-w', str(out), str(source)], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, TMPDIR=str(build)))
    assert run.returncode == 0, run.stderr[-2000:]
    wheels = [f for f in os.listdir(out) if f.endswith('.whl')]
    assert len(wheels) == 1, wheels
    return os.path.join(out, wheels[0])


def test_wheel_holds_the_library_and_not_the_ros_layer(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        metadata = z.read(next(n for n in names if n.endswith('.dist-info/METADATA'))).decode()
    for area in LIBRARY:
        assert f'project4/{area}/__init__.py' in names, area
    assert 'project4/localization/particle_filter.py' in names and 'project4/config_values.py' in names
    assert not [n for n in names if n.startswith('project4/ros/')]
    requires = [line.split(':', 1)[1].strip().lower() for line in metadata.splitlines()
                if line.startswith('Requires-Dist:')]
    assert {r.split()[0] for r in requires} >= {'numpy', 'scipy', 'opencv-python-headless', 'pyyaml'}
    assert not [r for r in requires if 'ros' in r.split()[0] and not r.startswith('rosbags')]


def test_localization_imports_from_the_wheel_without_rospy(wheel, tmp_path):
    with zipfile.ZipFile(wheel) as z:
        z.extractall(tmp_path)
    code = ('import sys; sys.modules["rospy"] = None\n'          # any `import rospy` now raises ImportError
            'import project4.localization, project4.sim.simulator, project4.mapping.slam\n'
            'assert project4.localization.__file__.startswith(sys.argv[1]), project4.localization.__file__\n')
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHONPATH', 'ROS_PACKAGE_PATH')}
    env['PYTHONPATH'] = str(tmp_path)
    run = subprocess.run([sys.executable, '-c', code, str(tmp_path)], capture_output=True, text=True, timeout=60,
                         env=env, cwd=str(tmp_path))
    assert run.returncode == 0, run.stderr[-2000:]
