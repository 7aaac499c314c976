"""launch/sim.launch.py (launch is not on PyPI, so it cannot run here): each argument is
declared with a description and converted to its sim_node parameter's type; read from the
file's own ARGUMENTS table, and its defaults parse to sim_node's defaults."""
import ast
from pathlib import Path

import yaml

from refuel_ros.ros.sim_node import PARAMETERS

LAUNCH = Path(__file__).resolve().parents[1] / 'launch' / 'sim.launch.py'


def _arguments():
    tree = ast.parse(LAUNCH.read_text())
    node = next(n for n in tree.body if isinstance(n, ast.Assign)
                and getattr(n.targets[0], 'id', '') == 'ARGUMENTS')
    return eval(compile(ast.Expression(node.value), str(LAUNCH), 'eval'),
                {'str': str, 'float': float, 'bool': bool, 'int': int})


def test_the_arguments_the_issue_asks_for_are_declared_and_described():
    arguments = _arguments()
    assert set(arguments) == {'scenario', 'real_time_factor', 'rate_hz', 'lockstep', 'record',
                              'namespace'}
    for name, (default, kind, text) in arguments.items():
        assert isinstance(default, str) and len(text) > 20, name


def test_each_argument_converts_to_its_parameter_type_and_default():
    for name, (default, kind, _) in _arguments().items():
        if kind is None:  # namespace: the node's, not a parameter
            continue
        expected = PARAMETERS[name][0]
        assert kind is type(expected), name
        value = yaml.safe_load(default) if kind is not str else default
        assert kind(value) == expected, name  # what ParameterValue(value_type=kind) gives


def test_every_declared_argument_is_used_by_the_node():
    text = LAUNCH.read_text()
    assert "namespace=LaunchConfiguration('namespace')" in text
    assert 'ParameterValue(LaunchConfiguration(name), value_type=kind)' in text
    assert "DeclareLaunchArgument(name, default_value=default, description=text)" in text
