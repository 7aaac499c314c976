"""Console entry points of the nodes (setup.py, scripts/).

The signal flag is installed before anything heavy is imported: importing rclpy, numpy and
the node takes about a second, and a Ctrl-C in that second used to be lost (the node then ran
on to its duration). A signal now seen at any time after this line stops the node cleanly.
"""
import importlib
import sys

from ..dependencies import missing
from .stopping import Signals
from .usage import check_arguments, print_usage, wants_help


def _run(module):
    signals = Signals().install()
    try:
        node = importlib.import_module(f'refuel_ros.ros.{module}')
    except ModuleNotFoundError as exc:
        line = missing(exc, module)
        if line is None:
            raise
        print(line, file=sys.stderr)
        return 1
    if wants_help(sys.argv):
        return print_usage(node, module)
    status = check_arguments(sys.argv, module)
    if status is not None:
        return status
    return node.main(signals=signals)


def sim_node():
    return _run('sim_node')


def recorder_node():
    return _run('recorder_node')


def replay_node():
    return _run('replay_node')


def pd_controller():
    return _run('pd_controller')
