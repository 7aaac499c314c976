"""replay_node: republish a log's messages with their recorded timing (docs/logs.md).

Run:  ros2 run refuel_ros replay_node --ros-args -p log:=runs/oe -p rate:=10.0

Messages go out as the recorded CDR bytes, on their recorded topics (``remap`` entries
``/from:=/to`` rename them; ``topics`` restricts them), with each topic's recorded QoS
reliability and durability, spaced by their log times divided by ``rate``, optionally in a
``loop``. /clock is republished from the log; a log without /clock gets one built from its log
times, so use_sim_time consumers follow the replay. Pacing is on the steady clock.
"""
import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from rosgraph_msgs.msg import Clock

from ..errors import RefuelError, fold
from ..log import BagReader
from ..messages import CLOCK
from .lifetime import run_node
from .parameters import declare_all, describe
from .types import RclpyTypes


PARAMETERS = {
    'log': ('', describe('log directory or .mcap file (required)')),
    'rate': (1.0, describe('replay speed factor, in [0.001, 1e6]')),
    'loop': (False, describe('start again at the end')),
    'topics': ([''], describe('topics to replay; empty: all')),
    'remap': ([''], describe('renames, each "/from:=/to"')),
}
TOPICS = (
    ('(the log\'s topics)', '(as recorded)', 'out', 'recorded bytes and QoS, log timing'),
    ('/clock', 'rosgraph_msgs/Clock', 'out', 'from the log, or built from its log times'))


def _qos(bag, topic):
    """QoS of the first recorded offer of topic (reliable/volatile if none recorded)."""
    profiles = bag.offered_qos.get(topic) or [{}]
    first = profiles[0]
    return QoSProfile(
        depth=10 if topic != CLOCK else 1,
        reliability=ReliabilityPolicy.BEST_EFFORT if first.get('reliability') == 'best_effort'
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if first.get('durability') == 'transient_local' else DurabilityPolicy.VOLATILE)


class ReplayNode(Node):
    """Publishes a log as it reads it: the messages stream from the file in log-time order
    (the MCAP chunk index), so start-up does not grow with the log's length."""

    def __init__(self, **kwargs):
        super().__init__('replay_node', **kwargs)
        declare_all(self, PARAMETERS)
        path = self.get_parameter('log').value
        if not path:
            raise RefuelError('replay_node needs -p log:=<log directory>')
        self.rate = self.get_parameter('rate').value
        if not 1e-3 <= self.rate <= 1e6:  # 1e-300 would wait for ever between messages
            raise RefuelError(f'rate must be in [0.001, 1e6] (a speed factor), got '
                              f'{self.rate:g}')
        self.loop = self.get_parameter('loop').value
        wanted = [t for t in self.get_parameter('topics').value if t]
        remap = dict(r.split(':=', 1) for r in self.get_parameter('remap').value if ':=' in r)
        self.bag = BagReader(path)
        _check_span(self.bag)
        self.pubs = self._create_outputs(self.bag, wanted, remap)
        # the topics read from the log (a synthetic /clock is built, not read)
        self.from_log = [t for t in self.pubs if t in self.bag.topics
                         and t not in self.bag.foreign]
        if not self.from_log:
            raise RefuelError(f'{path}: no topic to replay'
                              + (f' of {", ".join(wanted)}' if wanted else ''))
        self.total = sum(self.bag.counts[t] for t in self.from_log)
        self.start = None
        self.published = 0  # messages of this pass
        self.lateness = []  # actual − scheduled publish time of every message (s)
        self._open_pass()
        self.done = self.pending is None
        self.get_logger().info(f'replaying {self.total} messages of {path} at '
                               f'{self.rate:g}x' + (', looping' if self.loop else ''))

    def _open_pass(self):
        """Start reading the log from its first message (pending: the next one, or None)."""
        self._reading = self.bag.raw_messages(self.from_log)
        self.pending = next(self._reading, None)
        self.t0 = self.pending[1] if self.pending else 0
        self._last_offset = None

    def _create_outputs(self, bag, wanted, remap):
        types = RclpyTypes()
        pubs, skipped = {}, []
        for topic, msgtype in bag.topics.items():
            if wanted and topic not in wanted:
                continue
            if topic in bag.foreign:  # no ROS 2 type to publish it as (json, unknown, none)
                skipped.append(f'{topic} ({bag.foreign[topic]})')
                continue
            try:
                cls = types[msgtype]
            except ImportError:  # tf2_msgs on the PyPI wheels: a type this install lacks
                skipped.append(f'{topic} ({msgtype.split("/")[0]} is not installed)')
                continue
            pubs[topic] = self.create_publisher(cls, remap.get(topic, topic), _qos(bag, topic))
        if skipped:
            self.get_logger().warning(fold('not replayed: ' + ', '.join(skipped), 400))
        if (CLOCK not in bag.topics or CLOCK in bag.foreign) and (not wanted or CLOCK in wanted):
            pubs[CLOCK] = self.create_publisher(Clock, CLOCK, _qos(bag, CLOCK))
            self._synthetic_clock = True
        else:
            self._synthetic_clock = False
        return pubs

    def tick(self):
        """Publish every message now due; return seconds until the next one."""
        if self.done:
            return 0.1
        now = time.monotonic()
        if self.start is None:
            self.start = now
        while self.pending is not None:
            topic, t_ns, data = self.pending
            offset = (t_ns - self.t0) * 1e-9
            due = self.start + offset / self.rate
            if due > now:
                return due - now
            if self._synthetic_clock and offset != self._last_offset:
                ns = t_ns - self.t0
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
                self.pubs[CLOCK].publish(clock)
            self.pubs[topic].publish(data)
            self.lateness.append(time.monotonic() - due)
            self.published += 1
            self._last_offset = offset
            self.pending = next(self._reading, None)
        if self.loop and self.published:
            self.start, self.published = None, 0
            self._open_pass()
            return 0.0
        self.done = True
        self.get_logger().info('replay finished')
        return 0.1


SPAN_MAX_S = 1e9  # the longest run any refuel_ros tool records (31 years)


def _check_span(bag):
    """Refuse a log whose times span more than any recording: a message at 2**63 - 1 ns
    would make the replay wait for centuries before it (a damaged or foreign log)."""
    first, last = bag.span_ns
    if (last - first) * 1e-9 > SPAN_MAX_S:
        raise RefuelError(f'{bag.mcap_path}: its log times span {(last - first) * 1e-9:.3g} s '
                          f'(from {first} to {last} ns), more than any recording '
                          f'({SPAN_MAX_S:g} s); not replayed')


def _loop(node, stopping):
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stopping() and not node.done:
        executor.spin_once(timeout_sec=min(node.tick(), 0.05))


def main(args=None, signals=None):
    return run_node('replay_node', ReplayNode, _loop, args, signals)
