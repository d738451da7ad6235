"""Fill a component's frozen config dataclass from the ROS parameter server."""
import dataclasses
import sys

import rospy

from project4.config_values import config_from_values


def load_config(config_class, ns='~', aliases=None):
    """An instance of `config_class` with every field read from `ns` + field name, else its default.

    aliases: {param name: field name} for parameters whose ROS name is not a Python identifier
    (e.g. `str` in slam_gmapping). Values are converted to the type of the field's default; the
    result's `validate()` is called when it has one. A bad value raises ValueError naming the parameter.
    """
    names = [f.name for f in dataclasses.fields(config_class)] + list(aliases or ())
    values = {name: rospy.get_param(ns + name) for name in names if rospy.has_param(ns + name)}
    return config_from_values(config_class, values, aliases=aliases, prefix=ns)


def load_config_or_exit(config_class, ns='~', aliases=None):
    """load_config, but a bad value stops the node with one clear line (for node start-up)."""
    try:
        return load_config(config_class, ns, aliases)
    except ValueError as e:
        rospy.logfatal(str(e))
        sys.stderr.write(f'{rospy.get_name()}: {e}\n')
        sys.exit(2)
