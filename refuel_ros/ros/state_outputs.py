"""sim_node's outputs: the state topics, /clock, refuel/markers, /tf (with /tf_static where
tf2_msgs is installed) and /diagnostics, published (and recorded) each step, and the wait at
exit until reliable readers have them all."""
import collections
import math
import time

from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray

from ..errors import fold
from ..frames import TF, TF_STATIC, TF_TYPE, FrameBuilder
from ..markers import MARKERS
from ..messages import CLOCK, TYPES, output_topics, sensor_topics, stamp_ns
from .lifetime import say

ACK_WAIT_S = 2.0  # wall seconds at exit for reliable subscribers to take the last steps


class StateOutputs:
    """Publishers of one node's outputs, and what went out (markers_sent, publish_refused)."""

    def __init__(self, node, p, builder, picture, recording):
        self.node, self.builder, self.picture, self.recording = node, builder, picture, recording
        reliability = (ReliabilityPolicy.RELIABLE if p['state_reliability'] == 'reliable'
                       else ReliabilityPolicy.BEST_EFFORT)
        # Deep: a reliable reader that stalls (a recorder on a loaded machine) is re-sent what
        # it missed from this history; at depth 10 a 30 ms stall at 1 200 steps/s lost steps.
        # Volatile: a late subscriber (ros2 topic echo, a controller) starts at the present.
        # Transient local handed each one the whole history, 10 s old at 100 Hz, before the
        # present (issue 25); a recorder started first has the run from step 0 by
        # wait_for_subscribers instead (the node holds step 0 until it matched).
        self.state_qos = QoSProfile(depth=p['state_depth'], reliability=reliability,
                                    durability=DurabilityPolicy.VOLATILE)
        self.topics = self._topics()
        self.pubs = {topic: node.create_publisher(node.types[msgtype], topic, self.state_qos)
                     for topic, msgtype in self.topics.items() if topic != CLOCK}
        self.clock_topic = node.resolve_topic_name(CLOCK)  # after remaps (/clock:=...)
        self.publish_clock = None
        self.set_clock(p['publish_clock'])
        self.markers_pub = node.create_publisher(
            node.types['visualization_msgs/msg/MarkerArray'], MARKERS, self.state_qos)
        self.diagnostics_pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.frames, self.tf_pub = self._frames()
        self.markers_hz = p['markers_hz']
        self._markers_due = -math.inf  # monotonic time from which the next markers may go out
        self.markers_sent = collections.deque(maxlen=1000)  # when they went out (monotonic)
        self.publish_refused = 0  # samples the middleware would not take (see send)
        self.sensor_messages = []  # this step's sensor messages (republished with its state)

    def _frames(self):
        """(FrameBuilder, /tf publisher), with /tf_static sent once, latched; (None, None)
        where tf2_msgs is not installed (the PyPI wheels): the markers need no TF."""
        node = self.node
        try:
            tf_type = node.types[TF_TYPE]
        except ImportError:
            node.get_logger().info('tf2_msgs is not installed: /tf and /tf_static are not '
                                   'published (refuel/markers are drawn in eci without TF)')
            return None, None
        frames = FrameBuilder(node.types, node.scenario)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.tf_static_pub = node.create_publisher(tf_type, TF_STATIC, latched)
        self.tf_static_pub.publish(frames.static(node.sim.t))
        return frames, node.create_publisher(tf_type, TF, self.state_qos)

    def all(self):
        """Every state publisher, /clock and refuel/markers included."""
        return [*self.pubs.values(), self.markers_pub]

    def _topics(self):
        node = self.node
        topics = output_topics(node.torque_sources, bool(node.slosh_labels),
                               bool(node.sim.wheel_names), bool(node.sim.panel_names))
        topics.update(sensor_topics(node.scenario.sensors))
        return topics

    def set_clock(self, on):
        """/clock exists only while publish_clock is true: a silent publisher would still
        count as a second clock in another stack's graph."""
        self.publish_clock = on
        if on and CLOCK not in self.pubs:
            self.pubs[CLOCK] = self.node.create_publisher(self.node.types[TYPES[CLOCK]], CLOCK,
                                                          self.state_qos)
        elif not on and CLOCK in self.pubs:
            self.node.destroy_publisher(self.pubs.pop(CLOCK))

    def register(self, inputs):
        """Every output, and the inputs (topic -> subscription), in the node's recording."""
        record = self.recording
        for topic, msgtype in self.topics.items():
            name = self.clock_topic if topic == CLOCK else self.pubs[topic].topic_name
            record.add_topic(name, msgtype, self.state_qos, fixed=True)
        record.add_topic(self.markers_pub.topic_name, 'visualization_msgs/msg/MarkerArray',
                         self.markers_pub.qos_profile, fixed=True)
        record.add_topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                         self.diagnostics_pub.qos_profile)
        for topic, sub in inputs.items():
            record.add_topic(self.node.resolve_topic_name(topic), TYPES[topic], sub.qos_profile)

    def publish(self, sample, fresh=True):
        """Publish one step's outputs; record them all first, so that a signal landing
        mid-publish (rcl then raises) never leaves a step half-recorded. When recording, the
        recorded bytes are what is published (serialized once, not twice). fresh: a new step,
        whose sensors are read (else the step's readings are sent again)."""
        node = self.node
        out = [(CLOCK, self.builder.clock(sample.t))] if self.publish_clock else []
        out += self.builder.messages(sample)
        if fresh:
            readings = node.sensors.read(sample.t, stamp_ns(sample.t),
                                         lambda: node.sim.sensor_truth(
                                             node.sensors.imu_position, sample))
            self.sensor_messages = self.builder.sensor_messages(readings, node.sensors)
        out += self.sensor_messages
        if self.recording.active:
            ns = stamp_ns(sample.t)
            out = [(topic, self.recording.write(self.pubs[topic].topic_name, ns, msg) or msg)
                   for topic, msg in out]
        for topic, msg in out:
            self.send(self.pubs[topic], msg)
        self._markers(sample)

    def publish_diagnostics(self, msg, ns):
        self.send(self.diagnostics_pub, self.recording.write('/diagnostics', ns, msg) or msg)

    def send(self, publisher, msg):
        """publish(). A reliable reader that stops taking data (a frozen or dead recorder)
        fills the writer's history, and Fast DDS then refuses the sample after its blocking
        time (rmw 'cannot publish data'): counted on /diagnostics and warned, the run goes on.
        A refusal while rclpy shuts down (a signal) still ends the loop."""
        try:
            publisher.publish(msg)
        except RCLError as exc:
            if not self.node.context.ok():
                raise
            self.publish_refused += 1
            self.node.warn(('publish_refused', f'{publisher.topic_name}: the middleware '
                            f'refused a sample ({fold(exc, 120)}); a reliable subscriber has '
                            'stopped taking data. Counted as publish_refused on /diagnostics;'
                            ' the run goes on.'))

    def _markers(self, sample):
        """refuel/markers at most markers_hz per wall second (drawing costs ~1 ms, far more
        than a step), always for step 0 and the last."""
        now = time.monotonic()
        if self.markers_hz <= 0.0 or (now < self._markers_due and self.node.steps > 0
                                      and not self.node.at_end()):
            return
        # the next slot one period after the one that was due, so the rate holds at
        # markers_hz with discrete steps; after a pause (behind by more), a period from now
        period = 1.0 / self.markers_hz
        due = self._markers_due + period
        self._markers_due = due if due > now - period else now + period
        self.markers_sent.append(now)
        msg = self.picture.markers(sample)
        self.send(self.markers_pub, self.recording.write(self.markers_pub.topic_name,
                                                         stamp_ns(sample.t), msg) or msg)
        if self.frames is not None:  # with the picture: what a viewer draws it by
            self.send(self.tf_pub, self.frames.transforms(sample))

    def wait_for_acks(self):
        """A reliable reader still taking the last steps loses them if the writer goes now;
        wait for its acknowledgements, ACK_WAIT_S at most in all (a dead reader must not
        hold the exit)."""
        if not self.node.context.ok():
            return
        deadline = time.monotonic() + ACK_WAIT_S
        # every reliable publisher a recorder takes: the state topics, /clock, the markers
        # (they were left out, and a recorder lost the last markers uncounted), /diagnostics
        for pub in [*self.pubs.values(), self.markers_pub, self.diagnostics_pub]:
            left = deadline - time.monotonic()
            if left <= 0.0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                say(self.node, 'exiting before every reliable subscriber acknowledged the last '
                    f'steps (waited {ACK_WAIT_S:g} s)')
                return
