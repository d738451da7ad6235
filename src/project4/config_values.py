"""Typed component configs from loose values: ROS parameters, YAML files, `name=value` command-line items.

Every component keeps its parameter defaults in one frozen dataclass; this module turns values from any
source into an instance of it, converting each value to the type of the field's default and naming the
parameter in the error when a value does not fit.
"""
import dataclasses
import difflib

import yaml


def field_default(field):
    """The default value of a dataclass field (None when it has none)."""
    if field.default is not dataclasses.MISSING:
        return field.default
    if field.default_factory is not dataclasses.MISSING:
        return field.default_factory()
    return None


def coerce(name, value, default):
    """`value` converted to the type of `default` (bool, int, float, str, tuple); ValueError naming `name`."""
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
        raise ValueError(f'parameter {name}: expected {type(default).__name__}, got {value!r}') from None
    return value


def config_from_values(config_class, values, aliases=None, prefix='', source=''):
    """An instance of `config_class` with `values` ({parameter name: value}) over its defaults, validated.

    aliases: {parameter name: field name} for names that are not Python identifiers (slam_gmapping's
    `str`). An unknown name or a value of the wrong type raises ValueError naming it as prefix + name
    (e.g. the node's `~`), after `source` (e.g. the YAML file's path) when given.
    """
    fields = {f.name: f for f in dataclasses.fields(config_class)}
    aliases = aliases or {}
    where = f'{source}: ' if source else ''
    typed = {}
    for name, value in values.items():
        field = fields.get(aliases.get(name, name))
        if field is None:
            raise ValueError(f'{where}unknown {config_class.__name__} parameter {prefix}{name}')
        try:
            typed[field.name] = coerce(prefix + name, value, field_default(field))
        except ValueError as e:
            raise ValueError(f'{where}{e}') from None
    config = config_class(**typed)
    if hasattr(config, 'validate'):
        config.validate()
    return config


def parse_assignments(items, config_class=None):
    """['name=value', ...] (command-line overrides) -> {name: value}, each value read as YAML.

    With `config_class`, a value for a field whose default is a string stays the raw text (YAML would
    turn `no` or `null` into a bool or None). A malformed item raises ValueError naming it.
    """
    text_fields = set()
    if config_class is not None:
        text_fields = {f.name for f in dataclasses.fields(config_class) if isinstance(field_default(f), str)}
    out = {}
    for item in items or ():
        name, sep, value = item.partition('=')
        if not sep or not name:
            raise ValueError(f'{item!r}: expected name=value')
        if name in text_fields or not value:
            out[name] = value
            continue
        try:
            out[name] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ValueError(f'{item!r}: {value!r} is not a valid value') from None
    return out


def unknown_parameter_warnings(node, names, known, prefix='~'):
    """One warning per name in `names` that is not in `known`, naming the closest known one.

    node: the node's name as the warning shows it; names: the parameter names found (e.g. the node's
    private parameters on the ROS parameter server, without the namespace); known: every name the node
    reads (its config's fields and aliases, and the parameters it reads itself). A name whose closest
    known names are too far apart (difflib similarity below 0.6) gets a warning without a suggestion.
    Returns the warnings in the order of sorted(names), e.g.
    ['amcl: unknown parameter ~max_particle (did you mean max_particles?)'].
    """
    known = sorted(set(known))
    warnings = []
    for name in sorted(set(names) - set(known)):
        close = difflib.get_close_matches(name, known, n=1)
        if not close:
            # Case and separator slips ('maxParticles', 'max-particles') score low on raw strings.
            folded = {k.lower().replace('_', ''): k for k in known}
            match = difflib.get_close_matches(name.lower().replace('_', '').replace('-', ''), list(folded), n=1)
            close = [folded[m] for m in match]
        hint = f' (did you mean {close[0]}?)' if close else ''
        warnings.append(f'{node}: unknown parameter {prefix}{name}{hint}')
    return warnings
