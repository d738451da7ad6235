"""Fill a component's frozen config dataclass from the ROS parameter server."""
import dataclasses
import sys

import rospy


def load_config(config_class, ns='~', aliases=None):
    """An instance of `config_class` with every field read from `ns` + field name, else its default.

    aliases: {param name: field name} for parameters whose ROS name is not a Python identifier
    (e.g. `str` in slam_gmapping). Values are converted to the type of the field's default; the
    result's `validate()` is called when it has one. A bad value raises ValueError naming the parameter.
    """
    values = {}
    names = {f.name: f.name for f in dataclasses.fields(config_class)}
    names.update({param: field for param, field in (aliases or {}).items()})
    for param, field_name in names.items():
        key = ns + param
        if not rospy.has_param(key):
            continue
        field = next(f for f in dataclasses.fields(config_class) if f.name == field_name)
        default = _default_of(field)
        values[field_name] = _coerce(key, rospy.get_param(key), default)
    config = config_class(**values)
    if hasattr(config, 'validate'):
        config.validate()
    return config


def _default_of(field):
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return None


def _coerce(key, value, default):
    """Convert a parameter value to the type of the default (int/float/bool/str/tuple)."""
    try:
        if isinstance(default, bool):
            if isinstance(value, str):
                if value.lower() in ('true', '1', 'yes'):
                    return True
                if value.lower() in ('false', '0', 'no'):
                    return False
                raise ValueError(value)
            return bool(value)
        if isinstance(default, int):
            if isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            return int(value)
        if isinstance(default, float):
            return float(value)
        if isinstance(default, str):
            return str(value)
        if isinstance(default, tuple):
            return tuple(value)
    except (TypeError, ValueError):
        raise ValueError(f'parameter {key}: expected {type(default).__name__}, got {value!r}') from None
    return value


def load_config_or_exit(config_class, ns='~', aliases=None):
    """load_config, but a bad value stops the node with one clear line (for node start-up)."""
    try:
        return load_config(config_class, ns, aliases)
    except ValueError as e:
        rospy.logfatal(str(e))
        sys.stderr.write(f'{rospy.get_name()}: {e}\n')
        sys.exit(2)
