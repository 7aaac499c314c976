"""The safe YAML loader and the reading of a whole scenario, section by section."""
import re

import yaml

from ..errors import ScenarioError
from . import spec
from .actuators import ACTUATORS, read_actuators
from .bodies import BODY, read_bodies
from .checks import check_inertia, check_parts
from .environment import ENVIRONMENT, THRUSTER, read_environment, read_thrusters
from .fields import FILE_MAX_BYTES, NODES_MAX, Section, SHOW_CHARS, show
from .model import Scenario, VERSION
from .orbit import ATTITUDE, ORBIT, read_attitude, read_orbit
from .sensors import SENSORS, read_sensors
from .tanks import TANK, read_tanks
from .transfer import TRANSFER, read_transfer

# The whole file, section by section (scenario/schema.py writes its JSON Schema from this).
SCENARIO = spec.Block({
    'version': spec.raw({'const': VERSION}, doc='the format version'),
    'name': spec.name(),
    'description': spec.raw({'type': 'string'}, ''),
    'bodies': spec.Items(BODY, doc='the dry structures, stack coordinates'),
    'tanks': spec.Items(TANK),
    'transfer': TRANSFER,
    'orbit': ORBIT,
    'attitude': ATTITUDE,
    'environment': ENVIRONMENT,
    'thrusters': spec.Items(THRUSTER, optional=True, doc='scheduled thrusters (plumes)'),
    'actuators': ACTUATORS,
    'sensors': SENSORS,
})


# --------------------------------------------------------------------------- loading

class UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys instead of keeping the last one silently, and
    documents whose alias expansion would exceed NODES_MAX nodes."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:  # unhashable: the base class reports it
                continue
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f'duplicate key {show(key)}', key_node.start_mark)
        return super().construct_mapping(node, deep)

    def get_single_node(self):
        node = super().get_single_node()
        _check_expansion(node)
        return node


def _check_expansion(root):
    """Count nodes as the constructor would visit them, with aliases expanded; stop past
    NODES_MAX (the walk costs at most that many steps, whatever the aliasing)."""
    stack, count = [root], 0
    while stack:
        node = stack.pop()
        count += 1
        if count > NODES_MAX:
            raise yaml.constructor.ConstructorError(
                None, None, f'more than {NODES_MAX} values once aliases are expanded',
                node.start_mark)
        if isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)
        elif isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                stack.extend((key, value))


# YAML 1.1 (PyYAML) reads 490.0e3 as a string; accept YAML 1.2 floats as people write them.
UniqueKeyLoader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$'
               r'|^[-+]?\.(inf|Inf|INF)$|^\.(nan|NaN|NAN)$'),
    list('-+0123456789.'))


def scenario_data(text):
    """The dictionary of a scenario's YAML text as parse_scenario reads it (YAML 1.2 floats
    such as 490.0e3 are numbers); for text that parse_scenario accepted already."""
    return yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)


def scenario_from_dict(data, source='<scenario>', text=None):
    """Validate a scenario given as a dictionary (as parsed from YAML)."""
    top = Section(data, '', source, SCENARIO)
    version = top.get('version')
    if type(version) is not int or version != VERSION:  # True == 1 in Python
        top.fail(f'unsupported version {show(version)}; this refuel_ros reads version '
                 f'{VERSION}',
                 'version')
    name = top.get('name')
    description = top.get('description')
    if not isinstance(description, str):
        top.fail('must be a string', 'description')
    bodies = read_bodies(top)
    tanks = read_tanks(top, bodies)
    transfer = read_transfer(top, tanks)
    orbit = read_orbit(top)
    attitude = read_attitude(top, orbit)
    environment = read_environment(top, orbit)
    thrusters = read_thrusters(top, bodies, environment)
    wheels, rcs = read_actuators(top, bodies, tanks, transfer)
    sensors = read_sensors(top)
    top.done()
    if text is None:
        text = yaml.safe_dump(data, sort_keys=False)
    scenario = Scenario(name, description.strip(), bodies, tanks, transfer, orbit, attitude,
                        environment, thrusters, source, text, wheels, sensors, rcs)
    check_inertia(scenario, source)
    check_parts(scenario, source)
    return scenario


def parse_scenario(text, source='<scenario>'):
    """Validate a scenario given as YAML text."""
    if len(text) > FILE_MAX_BYTES:
        raise ScenarioError(f'{source}: {len(text)} characters; a scenario is at most '
                            f'{FILE_MAX_BYTES} bytes')
    try:
        data = yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        raise ScenarioError(f'{source}{_yaml_problem(exc)}') from None
    except RecursionError:
        raise ScenarioError(f'{source}: not valid YAML: nested too deeply') from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of more than 4300 digits
        raise ScenarioError(f'{source}: not valid YAML: {_value_problem(exc)}') from None
    except (TypeError, AttributeError):  # PyYAML's constructors on a node of the wrong kind
        raise ScenarioError(f'{source}: not valid YAML: a tag on a node it does not fit '
                            '(such as !!set on a sequence)') from None
    return scenario_from_dict(data, source, text)


def _value_problem(exc):
    """What PyYAML's constructors raised, said for a user: int() of a decimal of more than
    4 300 digits raises a message about sys.set_int_max_str_digits."""
    if 'integer string conversion' in str(exc):
        return 'an integer of more than 4 300 digits (no scenario value is that large)'
    return str(exc)[:SHOW_CHARS]


def _yaml_problem(exc):
    """':LINE:COL: not valid YAML: problem', without the snippet of the file PyYAML adds
    (which would echo any file a user points us at)."""
    mark = getattr(exc, 'problem_mark', None) or getattr(exc, 'context_mark', None)
    where = f':{mark.line + 1}:{mark.column + 1}' if mark is not None else ''
    problem = getattr(exc, 'problem', None) or getattr(exc, 'context', None) or 'syntax error'
    if len(problem) > 3 * SHOW_CHARS:  # a problem may quote a tag or a key of any length
        problem = problem[:3 * SHOW_CHARS - 3] + '...'
    return f'{where}: not valid YAML: {problem}'
