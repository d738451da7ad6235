"""Fill a component's frozen config dataclass from the ROS parameter server, and flag misspelt parameters."""
import dataclasses
import sys

import rospy

from project4.config_values import config_from_values, unknown_parameter_warnings


def parameter_names(ns='~'):
    """The top-level names of the parameters on the server under `ns` ('~': this node's private ones)."""
    prefix = rospy.resolve_name(ns).rstrip('/') + '/'
    return sorted({name[len(prefix):].split('/')[0] for name in rospy.get_param_names()
                   if name.startswith(prefix) and len(name) > len(prefix)})


def warn_unknown_parameters(known, ns='~'):
    """Log a warning for each parameter under `ns` that is not in `known`, naming the closest known name.

    known: every parameter name the node reads. Returns the warnings (also logged with rospy.logwarn).
    """
    node = rospy.get_name().lstrip('/')
    warnings = unknown_parameter_warnings(node, parameter_names(ns), known, prefix='~' if ns == '~' else ns)
    for line in warnings:
        rospy.logwarn(line)
    return warnings


def load_config(config_class, ns='~', aliases=None, known=()):
    """An instance of `config_class` with every field read from `ns` + field name, else its default.

    aliases: {param name: field name} for parameters whose ROS name is not a Python identifier
    (e.g. `str` in slam_gmapping). known: the parameters under `ns` the node reads itself, outside the
    config. Any other parameter found under `ns` (a misspelt name) gets a warning naming the closest known
    one. Values are converted to the type of the field's default; the result's `validate()` is called
    when it has one. A bad value raises ValueError naming the parameter.
    """
    names = [f.name for f in dataclasses.fields(config_class)] + list(aliases or ())
    warn_unknown_parameters(names + list(known), ns)
    values = {name: rospy.get_param(ns + name) for name in names if rospy.has_param(ns + name)}
    return config_from_values(config_class, values, aliases=aliases, prefix=ns)


def load_config_or_exit(config_class, ns='~', aliases=None, known=()):
    """load_config, but a bad value stops the node with one clear line (for node start-up)."""
    try:
        return load_config(config_class, ns, aliases, known)
    except ValueError as e:
        rospy.logfatal(str(e))
        sys.stderr.write(f'{rospy.get_name()}: {e}\n')
        sys.exit(2)
