"""rviz/project4.rviz: its displays and topics, and (when rviz, Xvfb and ImageMagick exist) that it shows the map.

The screenshot test starts its own roscore on a free port, map_server with maps/mymap.yaml, Xvfb and rviz,
checks rviz subscribed to every enabled display's topic, then looks for the map in a screenshot. Set
PROJECT4_SKIP_GUI_TESTS=1 to skip it.
"""
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from scipy import ndimage

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), '..', '..'))
CONFIG = os.path.join(ROOT, 'rviz', 'project4.rviz')

# (display class, topic, enabled by default)
EXPECTED = [
    ('rviz/Map', '/map', True),
    ('rviz/LaserScan', '/scan', True),
    ('rviz/Polygon', '/simulator/footprint', True),
    ('rviz/Path', '/ground_truth/path', True),
    ('rviz/PoseArray', '/particlecloud', True),
    ('rviz/PoseWithCovariance', '/amcl_pose', True),
    ('rviz/MarkerArray', '/waypoints', True),
    ('rviz/Path', '/planned_path', True),
    ('rviz/MarkerArray', '/rrt_tree', False),
    ('rviz/TF', None, True),
]


def load_config():
    with open(CONFIG, encoding='utf-8') as f:
        return yaml.safe_load(f)


def display_topics(config):
    out = []
    for d in config['Visualization Manager']['Displays']:
        out.append((d['Class'], d.get('Topic', d.get('Marker Topic')), bool(d['Enabled'])))
    return out


def test_config_displays_and_frame():
    config = load_config()
    assert config['Visualization Manager']['Global Options']['Fixed Frame'] == 'map'
    assert display_topics(config) == EXPECTED
    assert config['Visualization Manager']['Views']['Current']['Class'] == 'rviz/TopDownOrtho'


def _stop(proc):
    """Stop a process started in its own process group, with everything it started."""
    if proc is None or proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=5)
    except ProcessLookupError:
        pass


def _subscribed_by(master, prefix):
    """Topics with a subscriber whose node name starts with `prefix`."""
    _, subscribers, _ = master.getSystemState()
    return {topic for topic, nodes in subscribers if any(n.startswith(prefix) for n in nodes)}


def _map_region(shot):
    """Inside rviz's render panel (background 48, 48, 48): bounding box and black fraction of white/black pixels."""
    labels, count = ndimage.label(np.all(shot == 48, axis=2))
    if count == 0:
        return None
    sizes = np.bincount(labels.ravel())[1:]
    if sizes.max() < 1000:
        return None
    rows, cols = np.nonzero(labels == 1 + int(np.argmax(sizes)))  # the panel, not the colour swatch
    panel = shot[rows.min():rows.max() + 1, cols.min():cols.max() + 1].astype(int)
    white = np.all(panel >= 235, axis=2)
    black = np.all(panel <= 20, axis=2)
    r, c = np.nonzero(white | black)
    if r.size < 1000:
        return None
    height, width = r.max() - r.min() + 1, c.max() - c.min() + 1
    return width / height, black.sum() / (white.sum() + black.sum()), r.size / (height * width)


@pytest.mark.skipif(os.environ.get('PROJECT4_SKIP_GUI_TESTS') == '1', reason='PROJECT4_SKIP_GUI_TESTS=1')
def test_rviz_shows_the_map(tmp_path):
    for tool in ('rviz', 'Xvfb', 'import', 'roscore'):
        if shutil.which(tool) is None:
            pytest.skip(f'{tool} not installed')
    rosgraph = pytest.importorskip('rosgraph')
    cv2 = pytest.importorskip('cv2')
    from project4.maps import load_map
    from project4.ros.free_port import free_port

    env = dict(os.environ, ROS_MASTER_URI=f'http://127.0.0.1:{free_port()}', ROS_LOG_DIR=str(tmp_path),
               ROS_HOME=str(tmp_path), LIBGL_ALWAYS_SOFTWARE='1')
    procs = []

    def start(cmd, **kw):
        p = subprocess.Popen(cmd, env=kw.pop('env', env), stdout=kw.pop('stdout', subprocess.DEVNULL),
                             stderr=subprocess.DEVNULL, start_new_session=True, **kw)
        procs.append(p)
        return p

    try:
        start(['roscore', '-p', env['ROS_MASTER_URI'].rsplit(':', 1)[1]])
        master = rosgraph.Master('/project4_rviz_test', master_uri=env['ROS_MASTER_URI'])
        deadline = time.monotonic() + 30
        while not master.is_online():
            assert time.monotonic() < deadline, 'roscore did not come up'
            time.sleep(0.3)
        start([sys.executable, os.path.join(ROOT, 'scripts', 'map_server'), os.path.join(ROOT, 'maps', 'mymap.yaml')])
        read_fd, write_fd = os.pipe()
        start(['Xvfb', '-displayfd', str(write_fd), '-screen', '0', '1280x1024x24', '-nolisten', 'tcp'],
              pass_fds=(write_fd,))
        os.close(write_fd)
        with os.fdopen(read_fd) as f:
            display = ':' + f.readline().strip()
        assert display != ':', 'Xvfb did not report a display'
        gui_env = dict(env, DISPLAY=display)
        start(['rviz', '-d', CONFIG], env=gui_env)

        wanted = {t for _, t, enabled in EXPECTED if t and enabled} | {'/tf'}
        deadline = time.monotonic() + 60
        while not wanted <= _subscribed_by(master, '/rviz'):
            assert procs[-1].poll() is None, 'rviz exited'
            assert time.monotonic() < deadline, f'rviz did not subscribe to {wanted - _subscribed_by(master, "/rviz")}'
            time.sleep(0.5)
        assert '/rrt_tree' not in _subscribed_by(master, '/rviz')  # disabled by default

        expected_black = load_map(os.path.join(ROOT, 'maps', 'mymap.yaml')).occupied.mean()
        shot_path = str(tmp_path / 'shot.png')
        region = None
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            time.sleep(2.0)
            subprocess.run(['import', '-display', display, '-window', 'root', shot_path], env=gui_env,
                           check=True, timeout=30, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            region = _map_region(cv2.imread(shot_path))
            if region is not None and abs(region[0] - 179 / 540) < 0.05:
                break
        assert region is not None, 'no map pixels in the render panel'
        aspect, black_fraction, fill = region
        assert aspect == pytest.approx(179 / 540, abs=0.05)  # a map-shaped region ...
        assert black_fraction == pytest.approx(expected_black, abs=0.1)  # ... with the map's share of walls
        assert fill > 0.9  # ... covered by map pixels
    finally:
        for p in reversed(procs):
            _stop(p)
