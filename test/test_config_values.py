"""Typed configs from loose values (project4.config_values): what ROS params, YAML and --set items become."""
import dataclasses

import pytest

from project4.config_values import coerce, config_from_values, parse_assignments, unknown_parameter_warnings
from project4.localization import AmclConfig


@dataclasses.dataclass(frozen=True)
class _Config:
    count: int = 3
    gain: float = 0.5
    enabled: bool = False
    name: str = 'odom'
    limits: tuple = (1.0, 2.0)
    str_: float = 0.1

    def validate(self):
        if self.count < 1:
            raise ValueError(f'count must be >= 1, got {self.count}')
        return self


def test_values_take_the_type_of_the_default():
    c = config_from_values(_Config, {'count': 7.0, 'gain': 2, 'enabled': 'true', 'name': 5, 'limits': [3, 4]})
    assert c == _Config(count=7, gain=2.0, enabled=True, name='5', limits=(3, 4))
    assert isinstance(c.count, int) and isinstance(c.gain, float)


@pytest.mark.parametrize('name, value', [('count', 2.5), ('gain', 'fast'), ('enabled', 'maybe'), ('limits', 3)])
def test_a_value_that_does_not_fit_names_the_parameter(name, value):
    with pytest.raises(ValueError, match=f'~{name}'):
        config_from_values(_Config, {name: value}, prefix='~')


def test_unknown_names_and_failed_validation_are_errors():
    with pytest.raises(ValueError, match='file.yaml: unknown _Config parameter nope'):
        config_from_values(_Config, {'nope': 1}, source='file.yaml')
    with pytest.raises(ValueError, match='count must be >= 1'):
        config_from_values(_Config, {'count': 0})


def test_aliases_map_ros_names_that_are_not_identifiers():
    assert config_from_values(_Config, {'str': 0.3}, aliases={'str': 'str_'}).str_ == 0.3


def test_assignments_are_read_as_yaml():
    assert parse_assignments(['a=1', 'b=0.5', 'c=true', 'd=beam', 'e=']) == \
        {'a': 1, 'b': 0.5, 'c': True, 'd': 'beam', 'e': ''}
    with pytest.raises(ValueError, match='expected name=value'):
        parse_assignments(['max_particles'])


def test_amcl_config_from_command_line_items():
    c = config_from_values(AmclConfig, parse_assignments(['max_particles=3000', 'laser_model_type=beam']))
    assert c.max_particles == 3000 and c.laser_model_type == 'beam'
    assert coerce('x', 1, 1.0) == 1.0 and isinstance(coerce('x', 1, 1.0), float)


def test_text_fields_stay_raw_and_bad_yaml_is_a_value_error():
    assert parse_assignments(['name=no', 'count=3'], _Config) == {'name': 'no', 'count': 3}
    with pytest.raises(ValueError, match='not a valid value'):
        parse_assignments(['limits=[1'])


def test_unknown_parameter_warnings_name_the_closest_known_parameter():
    known = [f.name for f in dataclasses.fields(AmclConfig)]
    warnings = unknown_parameter_warnings('amcl', ['max_particle', 'min_particles', 'laser_z_hti', 'zzz'], known)
    assert warnings == ['amcl: unknown parameter ~laser_z_hti (did you mean laser_z_hit?)',
                        'amcl: unknown parameter ~max_particle (did you mean max_particles?)',
                        'amcl: unknown parameter ~zzz']


def test_unknown_parameter_warnings_match_case_and_separator_slips():
    warnings = unknown_parameter_warnings('slam', ['LinearUpdate', 'max-urange'], ['linearUpdate', 'maxUrange', 'str'])
    assert warnings == ['slam: unknown parameter ~LinearUpdate (did you mean linearUpdate?)',
                        'slam: unknown parameter ~max-urange (did you mean maxUrange?)']


def test_known_parameters_and_aliases_give_no_warning():
    assert unknown_parameter_warnings('slam', ['str', 'linearUpdate'], ['str', 'str_', 'linearUpdate']) == []
    assert unknown_parameter_warnings('n', [], []) == []
