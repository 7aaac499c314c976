"""What every refuel_ros node's main() does around its loop (ros2/examples style)."""
import sys

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException

from ..errors import RefuelError


def run_node(name, make_node, loop, args=None):
    """rclpy.init, build the node, run loop(node) until it returns or a signal stops it, then
    close() (if the node has one), destroy and shut down. Returns the exit status: 0, or 2 for
    a RefuelError (one fatal line, no traceback)."""
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = make_node()
        loop(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RefuelError as exc:
        rclpy.logging.get_logger(name).fatal(str(exc))
        code = 2
    except Exception:
        # A SIGINT/SIGTERM that lands mid-publish shuts the context down under us; rcl then
        # raises from publish(). That is a clean stop, anything else is a real error.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            if hasattr(node, 'close'):
                node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


def declare(node, name, default, descriptor):
    """declare_parameter, with a wrong type or range (e.g. -p duration_s:=300 for a double)
    reported as a RefuelError naming the parameter and the fix."""
    try:
        return node.declare_parameter(name, default, descriptor)
    except InvalidParameterTypeException as exc:
        hint = ' with a decimal point, e.g. 300.0 rather than 300' \
            if isinstance(default, float) else ''
        raise RefuelError(f'parameter {name} must be a {type(default).__name__}{hint} '
                          f'({exc})') from None
    except InvalidParameterValueException as exc:
        raise RefuelError(f'parameter {name}: {exc}') from None


def say(node, text):
    """Log text, or print it to stderr once a signal has taken the context (and /rosout)."""
    if node.context.ok():
        node.get_logger().info(text)
    else:
        print(f'[{node.get_name()}] {text}', file=sys.stderr)
