"""dynamic_reconfigure for a node's frozen config dataclass, its description built at run time.

A ROS package generates its Config module from a .cfg file at build time (dynamic_reconfigure's
ParameterGenerator). Here the same description, the `type` that dynamic_reconfigure.server.Server takes
(config_description, defaults, min, max, level, type), comes from the dataclass itself: for each
reconfigurable field its type, its default (the dataclass's: defaults live in one place), its meaning (the
field's comment, project4.config_docs) and its (min, max) from the component's table (e.g.
project4.localization.config.RECONFIGURABLE). `rosrun dynamic_reconfigure dynparam set /amcl max_particles
1000` or dynamic_reconfigure.client then work as with a generated module.
"""
import dataclasses
from types import SimpleNamespace

import rospy

from project4.config_docs import field_docs

PARAM_TYPES = {bool: 'bool', int: 'int', float: 'double', str: 'str'}   # dataclass field type -> cfg type


def description_type(config_class, ranges):
    """The description dynamic_reconfigure's Server takes, for the fields of `config_class` named in `ranges`
    ({name: (min, max)}), in one group 'Default'; ValueError for a name that is not a field of it."""
    docs = {d.name: d for d in field_docs(config_class)}
    defaults = {f.name: f.default for f in dataclasses.fields(config_class)}
    params = []
    for name, (lo, hi) in ranges.items():
        if name not in defaults:
            raise ValueError(f'{config_class.__name__} has no field {name!r} to reconfigure')
        default = defaults[name]
        kind = PARAM_TYPES[type(default)]
        cast = type(default)
        unit = f'[{docs[name].unit}] ' if docs[name].unit else ''
        params.append({'name': name, 'type': kind, 'default': default, 'level': 0,
                       'description': unit + docs[name].meaning, 'min': cast(lo), 'max': cast(hi),
                       'edit_method': ''})
    group = {'name': 'Default', 'type': '', 'state': True, 'cstate': 'true', 'id': 0, 'parent': 0,
             'parameters': params, 'groups': [], 'srcline': 0, 'srcfile': '', 'class': 'DEFAULT',
             'parentclass': '', 'parentname': 'Default', 'field': 'default', 'upper': 'DEFAULT', 'lower': 'groups'}
    return SimpleNamespace(config_description=group,
                           defaults={p['name']: p['default'] for p in params},
                           min={p['name']: p['min'] for p in params},
                           max={p['name']: p['max'] for p in params},
                           level={p['name']: p['level'] for p in params},
                           type={p['name']: p['type'] for p in params},
                           all_level=0)


class LiveConfig:
    """A dynamic_reconfigure server in the node's private namespace for the `ranges` fields of its config.

    Each change becomes a new config (dataclasses.replace + validate()) handed to `apply(config)`; an invalid
    combination (e.g. max_particles below min_particles) is refused with a warning and the server reports
    the values still in effect. `config` is the one in effect. Without dynamic_reconfigure installed the node
    runs on, with a warning.
    """

    def __init__(self, config, ranges, apply):
        self.config = config
        self.ranges = dict(ranges)
        self.apply = apply
        self.casts = {f.name: type(f.default) for f in dataclasses.fields(config) if f.name in self.ranges}
        try:
            from dynamic_reconfigure.server import Server
        except ImportError as e:
            rospy.logwarn(f'{rospy.get_name()}: no dynamic_reconfigure ({e}): parameters are fixed at start')
            self.server = None
            return
        self.server = Server(description_type(type(config), self.ranges), self._on_change)

    def _on_change(self, values, _level):
        """Server callback: values (dynamic_reconfigure Config dict) -> the values in effect."""
        changes = {name: self.casts[name](values[name]) for name in self.ranges if name in values}
        try:
            new = dataclasses.replace(self.config, **changes).validate()
            if new != self.config:
                self.apply(new)
        except ValueError as e:
            rospy.logwarn(f'{rospy.get_name()}: reconfiguration refused: {e}')
            for name in self.ranges:
                values[name] = getattr(self.config, name)
            return values
        changed = {n: v for n, v in changes.items() if v != getattr(self.config, n)}
        if changed:
            rospy.loginfo(f'{rospy.get_name()}: reconfigured ' + ', '.join(f'{n} = {v}' for n, v in changed.items()))
        self.config = new
        return values
