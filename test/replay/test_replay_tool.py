"""tools/replay_amcl end to end on a short slice of the TurtleBot4 bag: figures printed, JSON and PNG written."""
import json
import os
from importlib.machinery import SourceFileLoader
from importlib.util import module_from_spec, spec_from_loader

import pytest
from data_paths import SHARED_DATA, missing_reason

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(REPO, 'tools', 'replay_amcl')
BAG = os.path.join(SHARED_DATA, 'logs', 'turtlebot4_mac', 'macfirst_floor_take_2')


def _load_tool():
    loader = SourceFileLoader('replay_amcl', TOOL)
    module = module_from_spec(spec_from_loader('replay_amcl', loader))
    loader.exec_module(module)
    return module


def test_param_parsing():
    tool = _load_tool()
    assert tool.parse_params(['max_particles=300', 'laser_sigma_hit=0.1', 'do_beamskip=true']) == \
        {'max_particles': 300, 'laser_sigma_hit': 0.1, 'do_beamskip': True}
    with pytest.raises(SystemExit, match='unknown AmclConfig parameter no_such_param'):
        tool.parse_params(['no_such_param=1'])
    with pytest.raises(SystemExit, match='max_particles: expected int'):
        tool.parse_params(['max_particles=many'])


@pytest.mark.skipif(not os.path.isdir(BAG), reason=missing_reason(BAG))
def test_turtlebot4_slice(tmp_path, capsys):
    tool = _load_tool()
    out_json, out_png = tmp_path / 'r.json', tmp_path / 'r.png'
    assert tool.main(['turtlebot4', '--t-end', '20', '--param', 'max_particles=500', '--param',
                      'min_particles=200', '--json', str(out_json), '--plot', str(out_png)]) == 0
    printed = capsys.readouterr().out
    assert 'near_wall_share' in printed and 'updates_per_s' in printed and 'realtime_factor' in printed
    figures = json.loads(out_json.read_text())
    assert figures['scans'] > 100 and 0.5 < figures['near_wall_share'] <= 1.0
    assert out_png.stat().st_size > 1000
