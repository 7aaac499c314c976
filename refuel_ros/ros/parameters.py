"""Parameters as every refuel_ros node declares them: a table of (default, descriptor), one
descriptor builder, and a declaration that takes an integer for a double (as users type
them: -p rate_hz:=100) and turns a wrong type or range into a RefuelError naming it."""
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from ..errors import RefuelError


def describe(text, read_only=True, low=None, high=None, integers=None):
    """A ParameterDescriptor; low and high: a range of doubles (rclpy then refuses
    out-of-range values, inf and nan at declaration and when set live); integers: (low,
    high) for an integer."""
    descriptor = ParameterDescriptor(description=text, read_only=read_only)
    if low is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high,
                                                              step=0.0)]
    if integers is not None:
        descriptor.integer_range = [IntegerRange(from_value=integers[0],
                                                 to_value=integers[1], step=1)]
    return descriptor


def declare_all(node, table):
    """Declare every parameter of table {name: (default, descriptor)}, in its order; returns
    {name: value}."""
    for name, (default, descriptor) in table.items():
        declare(node, name, default, descriptor)
    return {name: node.get_parameter(name).value for name in table}


def declare(node, name, default, descriptor):
    """declare_parameter, where a double parameter also takes an integer (-p rate_hz:=100, a
    launch argument 10, ros2 param set ... 5) as that number, and a wrong type or range is a
    RefuelError naming the parameter."""
    if isinstance(default, float) or (isinstance(default, list) and default
                                      and all(isinstance(v, float) for v in default)):
        _integer_override_as_double(node, name)
        _accept_integers(node)
    try:
        return node.declare_parameter(name, default, descriptor)
    except InvalidParameterTypeException as exc:
        raise RefuelError(f'parameter {name} must be {_kind(default)} ({exc})') from None
    except InvalidParameterValueException as exc:
        raise RefuelError(f'parameter {name}: {exc}') from None


def _kind(default):
    return {bool: 'a boolean (true or false)', int: 'an integer', float: 'a number',
            str: 'a string', list: 'a list'}.get(type(default), type(default).__name__)


def _as_double(param):
    """An INTEGER (INTEGER_ARRAY) Parameter as the same numbers in a DOUBLE (DOUBLE_ARRAY)
    one; anything else unchanged."""
    if param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY,
                         [float(v) for v in param.value])
    return param


def _integer_override_as_double(node, name):
    # rclpy reads overrides (-p, --params-file) typed as the YAML spelled them and refuses an
    # integer for a double; it keeps them in _parameter_overrides, with no public setter.
    override = node._parameter_overrides.get(name)
    if override is not None:
        node._parameter_overrides[name] = _as_double(override)


def _accept_integers(node):
    """Live sets (ros2 param set, SetParameters) of an integer to a double parameter become
    that number as a double, before rclpy checks the type and the range."""
    if getattr(node, '_refuel_integers_accepted', False):
        return
    node._refuel_integers_accepted = True

    def as_doubles(params):
        doubles = (Parameter.Type.DOUBLE, Parameter.Type.DOUBLE_ARRAY)
        return [_as_double(p) if node.has_parameter(p.name)
                and node.get_parameter(p.name).type_ in doubles else p for p in params]
    node.add_pre_set_parameters_callback(as_doubles)


STATUS_PERIOD_MIN = 0.1  # s: a status line more often than this floods the log


def check_period(name, value, low=STATUS_PERIOD_MIN):
    """A period whose 0 means "none": 0 or at least low (1e-9 is accepted by the range and
    would print thousands of lines a second)."""
    if 0.0 < value < low:
        raise RefuelError(f'parameter {name} must be 0 (none) or at least {low:g} s, '
                          f'got {value:g}')
    return value
