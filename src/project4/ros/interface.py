"""What a node exchanges with the ROS graph, declared once per node: topics, services, tf and parameters.

Each `project4.ros.<name>_node` module holds one `INTERFACE = NodeInterface(...)`. `tools/render_node_docs`
writes `docs/nodes/<executable>.md` from it and from the config dataclass's field comments
(project4.config_docs); `test/ros/test_node_docs.py` checks it against the node's source (every
rospy.Subscriber, Publisher, Service and ServiceProxy, the tf broadcasters and listeners, the config it
loads). Topic names are as the node passes them to rospy (relative names resolve in the node's namespace,
`~name` in its private one); a topic whose name is a parameter carries that parameter in `param` and its
default as `name`.
"""
import dataclasses
from dataclasses import dataclass, field
from typing import Optional


@dataclass(frozen=True)
class Topic:
    """A topic or service: name, type ('sensor_msgs/LaserScan', 'std_srvs/Empty'), what it carries.

    when: the parameter condition under which the node has it ('' = always), e.g. '~use_imu'.
    param: the parameter that sets the name ('' = fixed).
    """

    name: str
    type: str
    meaning: str
    when: str = ''
    param: str = ''


@dataclass(frozen=True)
class Transform:
    """A tf edge parent -> child that the node broadcasts or needs (frames as parameters or fixed names)."""

    parent: str
    child: str
    meaning: str
    static: bool = False
    when: str = ''


@dataclass(frozen=True)
class Param:
    """A private parameter the node reads itself, outside its config dataclass."""

    name: str
    type: str
    default: object
    meaning: str
    unit: str = ''


@dataclass(frozen=True)
class NodeInterface:
    """One node's declared interface. `config` is the frozen dataclass the node fills from `~` parameters;
    `sub_configs` ((namespace, dataclass), ...) those it fills from `~namespace/` parameters (e.g. the
    simulator's camera under `~camera/`)."""

    executable: str
    summary: str
    usage: str = ''
    config: Optional[type] = None
    sub_configs: tuple = ()
    aliases: dict = field(default_factory=dict)
    params: tuple = ()
    subscribes: tuple = ()
    publishes: tuple = ()
    services: tuple = ()
    service_calls: tuple = ()
    tf_broadcasts: tuple = ()
    tf_needs: tuple = ()
    notes: str = ''

    def parameter_names(self):
        """Every private parameter name the node reads: config fields, their aliases, `params`."""
        names = [f.name for f in dataclasses.fields(self.config)] if self.config is not None else []
        names += [f'{ns}/{f.name}' for ns, cls in self.sub_configs for f in dataclasses.fields(cls)]
        return names + list(self.aliases) + [p.name for p in self.params]

    def extra_parameter_names(self):
        """The names of `params` and of the sub-config namespaces: pass as load_config_or_exit(..., known=...)."""
        return tuple(p.name for p in self.params) + tuple(ns for ns, _ in self.sub_configs)
