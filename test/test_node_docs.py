"""docs/nodes/ is what tools/render_node_docs writes now, every parameter has a meaning, and each node's
declared INTERFACE matches what its source subscribes, advertises, serves, broadcasts and loads.

The source check reads the node module's syntax tree: the name and type given to every rospy (or
message_filters) Subscriber, Publisher, Service and ServiceProxy (a name from `config.<field>` is that field's default,
as is one of a loop over `config.<field>.split()`), the tf
broadcasters and listeners it constructs, the config class it passes to load_config_or_exit and the
private parameters it reads by literal name. The launch files' parameters are checked against the names
each node knows, as the node's start-up warning does.
"""
import ast
import dataclasses
import importlib
import inspect
import os

import pytest

from project4.config_docs import field_docs
from project4.config_values import unknown_parameter_warnings
from project4.ros.node_docs import ROOT, node_modules, render_all

NODES = node_modules()
ROSPY_KINDS = {'Subscriber': 'subscribes', 'Publisher': 'publishes', 'Service': 'services',
               'ServiceProxy': 'service_calls'}


def _module(executable):
    return importlib.import_module(NODES[executable])


def test_every_script_is_a_node_with_a_page():
    scripts = sorted(os.listdir(os.path.join(ROOT, 'scripts')))
    assert sorted(NODES) == scripts
    pages = render_all()
    assert sorted(pages) == sorted([f'{s}.md' for s in scripts] + ['README.md'])


def test_docs_nodes_are_what_the_generator_writes():
    folder = os.path.join(ROOT, 'docs', 'nodes')
    on_disk = sorted(f for f in os.listdir(folder) if f.endswith('.md'))
    pages = render_all()
    assert on_disk == sorted(pages), 'run tools/render_node_docs'
    for name, text in pages.items():
        with open(os.path.join(folder, name), encoding='utf-8') as f:
            assert f.read() == text, f'docs/nodes/{name} is stale: run tools/render_node_docs'


@pytest.mark.parametrize('executable', sorted(e for e in NODES if _module(e).INTERFACE.config is not None))
def test_every_config_field_has_a_meaning(executable):
    interface = _module(executable).INTERFACE
    for config in [interface.config] + [cls for _, cls in interface.sub_configs]:
        docs = field_docs(config)
        assert [d.name for d in docs] == [f.name for f in dataclasses.fields(config)]
        missing = [d.name for d in docs if not d.meaning]
        assert not missing, f'{config.__name__} fields without a comment giving their meaning: {missing}'


def test_field_docs_read_unit_meaning_continuation_and_section():
    from project4.localization import AmclConfig
    docs = {d.name: d for d in field_docs(AmclConfig)}
    assert (docs['update_min_d'].unit, docs['update_min_d'].section) == ('m', 'overall filter')
    assert docs['update_min_d'].meaning.startswith('translation needed before a filter update')
    assert docs['laser_z_hit'].section == 'laser model' and docs['laser_z_hit'].unit == ''
    # a comment continued on the next lines (indented '#') is one meaning
    assert docs['global_particles'].meaning.endswith('its resampling keeps <= max_particles)')
    assert docs['update_min_a'].default_source == 'math.pi / 6.0'


def _loop_names(tree):
    """{loop variable: config field} of the loops `for topic in config.<field>.split()` (a list of topics)."""
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, (ast.For, ast.comprehension)) and isinstance(node.target, ast.Name):
            it = node.iter
            if (isinstance(it, ast.Call) and isinstance(it.func, ast.Attribute) and it.func.attr == 'split'
                    and isinstance(it.func.value, ast.Attribute)
                    and ast.unparse(it.func.value.value) in ('config', 'self.config', 'c')):
                out[node.target.id] = it.func.value.attr
    return out


def _resolve(module, config, node, loops=None):
    """(name, parameter or '') of a call's topic argument; loops: _loop_names of the module."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value, ''
    if isinstance(node, ast.Name) and node.id in (loops or {}):
        return getattr(config(), loops[node.id]), loops[node.id]
    if isinstance(node, ast.Name):
        return getattr(module, node.id), ''
    if isinstance(node, ast.Attribute) and ast.unparse(node.value) in ('config', 'self.config', 'c'):
        return getattr(config(), node.attr), node.attr
    raise AssertionError(f'cannot resolve the topic name {ast.unparse(node)!r}')


def _source_calls(module, config):
    """{kind: {(name, parameter, type)}} of the rospy calls in the module's source."""
    tree = ast.parse(inspect.getsource(module))
    loops = _loop_names(tree)
    found = {kind: set() for kind in ROSPY_KINDS.values()}
    constructed = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == 'TfListener':
            constructed.add('TransformListener')          # project4.ros.tf_lookup's listener
        if not isinstance(node, ast.Call) or not isinstance(node.func, ast.Attribute):
            continue
        owner, attr = ast.unparse(node.func.value), node.func.attr
        if owner in ('rospy', 'message_filters') and attr in ROSPY_KINDS:
            name, param = _resolve(module, config, node.args[0], loops)
            msg_type = node.args[1]
            short = msg_type.attr if isinstance(msg_type, ast.Attribute) else msg_type.id
            # a wire-compatible class (project4.ros.fast_messages) counts as the type it serializes
            short = getattr(getattr(module, short, None), '_type', short).split('/')[-1]
            if attr == 'Publisher' and name == '/tf':
                constructed.add('TransformBroadcaster')   # tf2_ros.TransformBroadcaster's topic, written directly
                continue
            found[ROSPY_KINDS[attr]].add((name, param, short))
        if owner == 'tf2_ros':
            constructed.add(attr)
    return found, constructed


def _declared(interface, kind):
    out = set()
    for t in getattr(interface, kind):
        name = getattr(interface.config(), t.param) if t.param else t.name
        short = 'AnyMsg' if t.type == 'any' else t.type.split('/')[-1]
        out.add((name, t.param, short))
    return out


@pytest.mark.parametrize('executable', sorted(NODES))
def test_interface_matches_the_node_source(executable):
    module = _module(executable)
    interface = module.INTERFACE
    assert interface.executable == executable
    found, constructed = _source_calls(module, interface.config)
    for kind in ROSPY_KINDS.values():
        assert _declared(interface, kind) == found[kind], f'{executable} {kind}: declared vs. in the source'
    static = any(e.static for e in interface.tf_broadcasts)
    dynamic = any(not e.static for e in interface.tf_broadcasts)
    assert ('StaticTransformBroadcaster' in constructed) == static
    assert ('TransformBroadcaster' in constructed) == dynamic
    assert ('TransformListener' in constructed) == bool(interface.tf_needs)


@pytest.mark.parametrize('executable', sorted(NODES))
def test_parameters_named_in_the_interface_exist(executable):
    interface = _module(executable).INTERFACE
    known = set(interface.parameter_names())
    words = []
    for t in interface.subscribes + interface.publishes + interface.services + interface.service_calls:
        words += [t.when.split()[0]] if t.when else []
        words += [t.param] if t.param else []
    for e in interface.tf_broadcasts + interface.tf_needs:
        words += [w for w in (e.parent, e.child) if w.startswith('~')]
        words += [e.when.split()[0]] if e.when else []
    unknown = {w.lstrip('~') for w in words} - known
    assert not unknown, f'{executable} INTERFACE names parameters it does not have: {sorted(unknown)}'


@pytest.mark.parametrize('executable', sorted(NODES))
def test_node_loads_the_declared_config_and_reads_only_known_parameters(executable):
    module = _module(executable)
    interface = module.INTERFACE
    tree = ast.parse(inspect.getsource(module))
    loads, reads = [], []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = ast.unparse(node.func)
            if func in ('load_config_or_exit', 'load_config'):
                loads.append(node)
            if func in ('rospy.get_param', 'rospy.has_param') and isinstance(node.args[0], ast.Constant):
                reads.append(node.args[0].value)
    if interface.config is None:
        assert not loads
    else:
        assert [ast.unparse(n.args[0]) for n in loads] == [interface.config.__name__] + [
            cls.__name__ for _, cls in interface.sub_configs]
        keywords = {k.arg: ast.unparse(k.value) for k in loads[0].keywords}
        assert ('aliases' in keywords) == bool(interface.aliases)
        assert ('known' in keywords) == bool(interface.params or interface.sub_configs)
        for (ns, _), call in zip(interface.sub_configs, loads[1:]):
            assert {k.arg: ast.literal_eval(k.value) for k in call.keywords}.get('ns') == f'~{ns}/'
    private = {name[1:] for name in reads if name.startswith('~')}
    assert private <= set(interface.parameter_names())


def _launch_files():
    folders = [os.path.join(ROOT, 'launch'), os.path.join(ROOT, 'test', 'rostest')]
    return sorted(os.path.join(d, f) for d in folders for f in os.listdir(d) if f.endswith(('.launch', '.test')))


def _project4_nodes(path):
    """[(node, its private parameter names)] of the project4 nodes a launch or .test file starts."""
    import rosgraph.names
    import roslaunch.config
    import roslaunch.xmlloader
    config = roslaunch.config.ROSLaunchConfig()
    roslaunch.xmlloader.XmlLoader().load(path, config, verbose=False)
    out = []
    for node in config.nodes:
        if node.package == 'project4' and node.type in NODES:
            full = rosgraph.names.ns_join(node.namespace, node.name)
            out.append((node, {key[len(full) + 1:].split('/')[0] for key in config.params
                               if key.startswith(full + '/')}))
    return out


@pytest.mark.parametrize('path', [p for p in _launch_files() if _project4_nodes(p)], ids=os.path.basename)
def test_launch_files_set_only_parameters_the_nodes_know(path):
    for node, names in _project4_nodes(path):
        assert not unknown_parameter_warnings(node.name, names, _module(node.type).INTERFACE.parameter_names())
