"""recorder_node: record live topics from any publisher into a rosbag2 MCAP log (docs/logs.md).

Run:  ros2 run refuel_ros recorder_node --ros-args -p output:=runs/live

Subscriptions are raw (the CDR bytes as received, no deserialise/re-serialise), with QoS
matched to the publishers as rosbag2's recorder matches them (reliable only if every publisher
offers it; transient_local only if every publisher offers it, and then the publisher's history
arrives first). sim_node's state is volatile: for the run from step 0, start this first and
sim_node with wait_for_subscribers:=1, which holds step 0 until every state topic matched.
Each topic's offered QoS is kept in the log as discovery reports it, one entry per publisher.
The graph is scanned every ``discovery_period_s`` so publishers that appear later are
recorded too. Log time is the recorder's clock at reception (wall time, or
sim time with use_sim_time:=true), as rosbag2 does; publish time is the DDS source timestamp.
The open chunk is closed every ``flush_period_s`` (wall), so a SIGKILL loses at most that
much: ``refuel log repair`` rebuilds the log from the chunks on disk. SIGINT/SIGTERM finalise.
"""
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..errors import LogWriteError, RefuelError
from ..log.bag import BagWriter
from .lifetime import run_node, say, spin
from .parameters import check_period, declare_all, describe
from .recording import offered_qos
from .sequence import SequenceCheck
from .types import RclpyTypes

DEFAULT_TOPICS = ('/clock', '/diagnostics')  # plus every topic under refuel/ (namespaced)


PARAMETERS = {
    'output': ('', describe('log directory to create (required)')),
    'topics': ([''], describe('topics to record; empty: every refuel/* topic, /clock and '
                              '/diagnostics')),
    'all_topics': (False, describe('record every topic')),
    'discovery_period_s': (0.25, describe('wall seconds between graph scans for new '
                                          'topics', low=0.001, high=3600.0)),
    'flush_period_s': (1.0, describe('wall seconds between chunk closes: the most a '
                                     'SIGKILL can lose (0: by size only)',
                                     low=0.0, high=3600.0)),
    'status_period_s': (5.0, describe('wall seconds between status lines (0: none)',
                                      low=0.0, high=3600.0)),
}
TOPICS = (
    ('refuel/*, /clock, /diagnostics', '(as published)', 'in', 'recorded raw, as offered'),
    ('/diagnostics', 'diagnostic_msgs/DiagnosticArray', 'out', 'messages recorded and lost'))


class RecorderNode(Node):
    """Writes every message of the selected topics to one log directory."""

    def __init__(self, **kwargs):
        super().__init__('recorder_node', **kwargs)
        declare_all(self, PARAMETERS)
        output = self.get_parameter('output').value
        if not output:
            raise RefuelError('recorder_node needs -p output:=<log directory>')
        self.topics = [t for t in self.get_parameter('topics').value if t]
        self.all_topics = self.get_parameter('all_topics').value
        self._sim_time = self.get_parameter('use_sim_time').value
        # every parameter is checked (declare) before the log directory is made: a bad one
        # must not leave a directory that blocks the next try
        self.bag = BagWriter(output, {'generator': 'recorder_node'})
        self.types = RclpyTypes()
        self.subscribed = {}
        self.count = 0
        self.bytes = 0
        self.lost = {}  # topic -> messages the middleware reports lost before we took them
        self.before_start = {}  # topic -> older than a late join: never ours to record
        self.sequence = SequenceCheck()  # the same, counted from the publishers' numbers
        self.taken = {}  # topic -> messages recorded
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)  # wall periods, also with sim time
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_timer(self.get_parameter('discovery_period_s').value, self._discover,
                          clock=steady)
        self.flushes = 0
        if self.get_parameter('flush_period_s').value > 0.0:
            self.create_timer(self.get_parameter('flush_period_s').value, self._flush,
                              clock=steady)
        period = check_period('status_period_s', self.get_parameter('status_period_s').value)
        if period > 0.0:
            self.create_timer(period, self._log_status, clock=steady)
        self._discover()
        self.get_logger().info(f'recording to {output}')

    def _wanted(self, name):
        if self.all_topics:
            return True
        if self.topics:
            return name in self.topics or name in [self.resolve_topic_name(t)
                                                   for t in self.topics]
        return name in DEFAULT_TOPICS or '/refuel/' in name

    def _discover(self):
        for name, type_names in self.get_topic_names_and_types():
            if name in self.subscribed or not self._wanted(name) or len(type_names) != 1:
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos:
                continue
            self._subscribe(name, type_names[0], infos)

    def _subscribe(self, name, msgtype, infos):
        try:
            msg_class = self.types[msgtype]
        except (ImportError, AttributeError, ValueError):
            self.get_logger().warning(f'{name}: type {msgtype} not installed, not recorded')
            self.subscribed[name] = None
            return
        offered = [i.qos_profile for i in infos]
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        qos = QoSProfile(depth=1000,
                         reliability=ReliabilityPolicy.RELIABLE if reliable
                         else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                         else DurabilityPolicy.VOLATILE)
        self.bag.add_topic(name, msgtype, type_hash=str(infos[0].topic_type_hash),
                           qos=[offered_qos(q) for q in offered])
        self.lost[name] = 0
        self.before_start[name] = 0
        self.sequence.add_topic(name)
        self.taken[name] = 0
        events = SubscriptionEventCallbacks(
            message_lost=lambda info, n=name: self._on_lost(n, info))
        self.subscribed[name] = self.create_subscription(
            msg_class, name, lambda data, info, n=name: self._on_message(n, data, info), qos,
            raw=True, event_callbacks=events)
        self.get_logger().info(f'recording {name} [{msgtype}]')

    def _on_message(self, name, data, info):
        """Write one message, then drain whatever else is queued on the topic.

        The executor costs far more per callback than writing a message does (task, guard
        conditions, wait set); taking the backlog here, with the same take_message call the
        executor makes, lets one callback record a burst.
        """
        self._write(name, data, info)
        sub = self.subscribed.get(name)
        if sub is None:
            return
        with sub.handle:
            while True:
                taken = sub.handle.take_message(sub.msg_type, True)
                if taken is None:
                    return
                self._write(name, *taken)

    def _on_lost(self, name, info):
        """The middleware's message-lost event (as rosbag2's recorder counts them). Reported
        before the topic's first message, it is the part of a transient-local publisher's
        run that left its history before this recorder joined: counted apart, not a loss."""
        if self.taken[name] == 0:
            self.before_start[name] += info.total_count_change
            self.get_logger().info(
                f'{name}: joined late; {self.before_start[name]} earlier messages had left '
                'the publisher\'s history (recording from its oldest kept one)')
            return
        self.lost[name] += info.total_count_change
        self.get_logger().warning(f'{name}: {info.total_count_change} messages lost before '
                                  f'they could be recorded ({self.lost[name]} in all)',
                                  throttle_duration_sec=2.0)

    def losses(self):
        """topic -> messages lost: the gaps in its publishers' sequence numbers, or the
        middleware's events for a topic whose samples carry none (ros/sequence.py)."""
        check = self.sequence
        return {name: check.lost[name] if check.counts(name) else self.lost[name]
                for name in self.lost}

    def _before_start(self):
        check = self.sequence
        return {name: check.before_start[name] if check.counts(name)
                else self.before_start[name] for name in self.before_start}

    def _publish_diagnostics(self):
        losses = self.losses()
        lost = sum(losses.values())
        status = DiagnosticStatus(
            level=DiagnosticStatus.WARN if lost else DiagnosticStatus.OK,
            name=f'refuel_ros: {self.get_fully_qualified_name()}', hardware_id='recorder',
            message=f'{lost} messages lost' if lost else 'recording')
        values = {'messages_recorded': self.count, 'messages_lost': lost,
                  'messages_lost_events': sum(self.lost.values()),
                  'bytes_recorded': self.bytes}
        values.update({f'lost {name}': n for name, n in losses.items()})
        values['not_recorded_before_start'] = sum(self._before_start().values())
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.diagnostics_pub.publish(msg)

    def _write(self, name, data, info):
        """Log time: the middleware's reception time of this very message (rosbag2's
        received_timestamp), or the node's clock with use_sim_time; never one time for a
        burst taken together (a transient-local history arrives as one)."""
        received = info.get('received_timestamp') if not self._sim_time else None
        t_ns = received or self.get_clock().now().nanoseconds
        self.bag.write(name, t_ns, data, publish_ns=info.get('source_timestamp') or t_ns)
        if self.sequence.note(name, info):
            self.get_logger().warning(
                f'{name}: {self.sequence.lost[name]} messages lost in all (gaps in the '
                'publishers\' sequence numbers)', throttle_duration_sec=2.0)
        self.taken[name] += 1
        self.count += 1
        self.bytes += len(data)

    def _flush(self):
        self.bag.flush()
        self.flushes += 1

    def _log_status(self):
        recorded = sum(1 for s in self.subscribed.values() if s is not None)
        self.get_logger().info(f'{self.count} messages, {self.bytes / 1e6:.2f} MB from '
                               f'{recorded} topics')

    def close(self):
        """Finalise the log (summary, metadata.yaml), with the loss counts in custom_data."""
        if self.bag.failed is not None:  # already said once, by the fatal line
            return
        losses = self.losses()
        lost = sum(losses.values())
        custom = self.bag.custom_data
        custom['messages_lost'] = str(lost)
        custom.update({f'messages_lost {n}': str(c) for n, c in losses.items()})
        custom['messages_lost_events'] = str(sum(self.lost.values()))
        custom.update({f'messages_lost_events {n}': str(c) for n, c in self.lost.items()})
        custom.update({f'not_recorded_before_start {n}': str(c)
                       for n, c in self._before_start().items() if c})
        try:
            self.bag.close()
        except LogWriteError as exc:  # a full disk while finalising: said, and exit 1
            say(self, f'log could not be finalised: {exc}', level='error')
            self.exit_code = 1
            return
        say(self, f'log finalised: {self.count} messages' + (
            f', {lost} lost in the middleware before recording' if lost else ''))


def main(args=None, signals=None):
    return run_node('recorder_node', RecorderNode, spin, args, signals)
