"""The dynamic_reconfigure description built from the config dataclasses (project4.ros.reconfigure)."""
import dataclasses
import os

import pytest
import yaml

from project4.control.mission import RECONFIGURABLE as MAIN_RECONFIGURABLE
from project4.control.mission import MainConfig
from project4.localization import AmclConfig
from project4.localization.config import RECONFIGURABLE as AMCL_RECONFIGURABLE
from project4.ros.reconfigure import description_type

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
COMPONENTS = [(AmclConfig, AMCL_RECONFIGURABLE, 'config/localization.yaml'),
              (MainConfig, MAIN_RECONFIGURABLE, 'config/main.yaml')]


@pytest.mark.parametrize('config_class, ranges, yaml_file', COMPONENTS)
def test_the_description_carries_the_dataclass_defaults_types_and_meanings(config_class, ranges, yaml_file):
    t = description_type(config_class, ranges)
    params = t.config_description['parameters']
    assert [p['name'] for p in params] == list(ranges)
    for p in params:
        default = getattr(config_class(), p['name'])
        assert t.defaults[p['name']] == default and type(p['default']) is type(default)
        assert p['type'] == {int: 'int', float: 'double', bool: 'bool'}[type(default)]
        assert (t.min[p['name']], t.max[p['name']]) == ranges[p['name']]
        assert p['description'].strip()


@pytest.mark.parametrize('config_class, ranges, yaml_file', COMPONENTS)
def test_defaults_and_the_shipped_values_lie_in_the_ranges(config_class, ranges, yaml_file):
    """The server clamps the start values into the ranges: none of ours may be changed by it."""
    with open(os.path.join(ROOT, yaml_file), encoding='utf-8') as f:
        shipped = yaml.safe_load(f) or {}
    for values in (dataclasses.asdict(config_class()), shipped):
        for name, (lo, hi) in ranges.items():
            if name in values:
                assert lo <= values[name] <= hi, f'{name} = {values[name]} outside [{lo}, {hi}]'


def test_the_description_encodes_as_dynamic_reconfigure_does():
    encoding = pytest.importorskip('dynamic_reconfigure.encoding', reason='python3-dynamic-reconfigure missing')
    msg = encoding.encode_description(description_type(AmclConfig, AMCL_RECONFIGURABLE))
    assert [p.name for p in msg.groups[0].parameters] == list(AMCL_RECONFIGURABLE)
    assert {d.name: d.value for d in msg.max.ints}['max_particles'] == 10000
    assert {d.name: d.value for d in msg.dflt.doubles}['kld_err'] == AmclConfig().kld_err


def test_an_unknown_field_is_refused():
    with pytest.raises(ValueError, match='no_such'):
        description_type(AmclConfig, {'no_such': (0, 1)})
