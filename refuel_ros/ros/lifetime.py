"""What every refuel_ros node's main() does around its loop (ros2/examples style)."""
import functools
import sys
import traceback

import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from ..errors import RefuelError, fold
from .stopping import Signals


def run_node(name, make_node, loop, args=None, signals=None):
    """rclpy.init, build the node, run loop(node, stopping) until it returns or stopping()
    turns true (a signal; ``signals`` as installed by entry.py), then close() (if the node
    has one), destroy and shut down.

    Returns the exit status: 0; 2 for a RefuelError (one fatal line, no traceback); the
    node's ``exit_code`` if it set one; 130 when a second signal came while finalising (the
    log is finished all the same)."""
    if signals is None:  # entry.py installs them before the heavy imports
        signals = Signals().install()
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - RCLError: malformed --ros-args
        print(f'[FATAL] [{name}]: bad ROS arguments: {fold(exc, 300)}', file=sys.stderr)
        return 2
    node = None
    code = 0
    try:
        node = make_node()
        loop(node, signals)
    except RefuelError as exc:
        rclpy.logging.get_logger(name).fatal(exc.one_line())
        code = 2
    except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
        # rclpy's own parameters (use_sim_time:=maybe) fail inside Node.__init__
        rclpy.logging.get_logger(name).fatal(f'bad parameter: {fold(exc, 300)}')
        code = 2
    except Exception as exc:  # noqa: BLE001 - a bug: one line (traceback at debug level)
        logger = rclpy.logging.get_logger(name)
        logger.fatal(f'internal error, please report: {type(exc).__name__}: {fold(exc, 300)}')
        logger.debug(traceback.format_exc())
        code = 1
    finally:
        signals.finalising = True
        if node is not None:
            if hasattr(node, 'close'):
                node.close()
            node.destroy_node()
        rclpy.try_shutdown()
        signals.install()  # try_shutdown resets SIGINT to the default (death) on its way out
    code = code or getattr(node, 'exit_code', 0)  # e.g. 1: ran, but its recording failed
    if signals.count > 1:
        print(f'[{name}] stopped by {signals.count} signals; finished finalising first',
              file=sys.stderr)
        code = code or 130
    return code


def spin(node, stopping, period=0.1):
    """rclpy.spin that returns when stopping() is true (checked at least every period s)."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stopping():
        executor.spin_once(timeout_sec=period)


def say(node, text, level='info'):
    """Log text at level (info, warning, error), or print it to stderr once a signal has
    taken the context (and /rosout)."""
    if node.context.ok():  # one call per level: rclpy refuses two severities at one line
        if level == 'error':
            node.get_logger().error(text)
        elif level == 'warning':
            node.get_logger().warning(text)
        else:
            node.get_logger().info(text)
    else:
        tag = '' if level == 'info' else f'[{level.upper()}] '
        print(f'{tag}[{node.get_name()}] {text}', file=sys.stderr)


class CallbackGuard:
    """Wraps callbacks so that no exception leaves one: an unexpected error is logged
    (throttled), counted for /diagnostics and survived. A service answers success=False."""

    def __init__(self, node):
        self.node = node
        self.count = 0
        self.last = ''

    def __call__(self, callback):
        @functools.wraps(callback)
        def guarded(*args):
            try:
                return callback(*args)
            except Exception as exc:  # noqa: BLE001 - the point: nothing escapes a callback
                return self._survive(callback.__name__, exc, args)
        return guarded

    def _survive(self, name, exc, args):
        self.count += 1
        self.last = fold(f'{name}: {type(exc).__name__}: {exc}', 200)
        self.node.get_logger().error(
            f'unexpected error in {name}, survived (counted on /diagnostics): {self.last}',
            throttle_duration_sec=2.0)
        response = args[-1] if args else None
        if hasattr(response, 'success') and hasattr(response, 'message'):
            response.success, response.message = False, f'internal error: {self.last}'
            return response
        return None
