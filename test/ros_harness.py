"""Drive a SimNode and a probe node on one executor, with bounded waits and no sleeps."""
import math
import time

from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from refuel_ros.environment.model import SOURCES
from refuel_ros.messages import IMU, STAR_TRACKER, TYPES, output_topics
from refuel_ros.ros.sim_node import SimNode
from refuel_ros.ros.types import RclpyTypes

DEADLINE_S = 20.0
SENSOR_TOPICS = {IMU: TYPES[IMU], STAR_TRACKER: TYPES[STAR_TRACKER]}


class Harness:
    """A sim_node under test plus a probe that records everything it publishes."""

    def __init__(self, context, args=None, **params):
        self.context = context
        self.probe = Node('probe', context=context)
        self.received = {}
        types = RclpyTypes()
        sources = ('mass_flow', 'control', 'thrusters', 'jet_damping') + SOURCES + ('total',)
        topics = dict(output_topics(sources, slosh=True, wheels=True, panels=True),
                      **SENSOR_TOPICS)
        for topic, msgtype in topics.items():
            self._listen(topic, types[msgtype])
        self._listen('/diagnostics', types['diagnostic_msgs/msg/DiagnosticArray'])
        params.setdefault('name_check_s', 0.0)  # each test has a domain of its own
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = SimNode(context=context, parameter_overrides=overrides,
                            cli_args=args)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.executor.add_node(self.probe)

    def _listen(self, topic, msg_type):
        # Deep reader queue, so a burst of steps is all kept until the executor serves it.
        qos = QoSProfile(depth=10000, reliability=ReliabilityPolicy.BEST_EFFORT
                         if topic == '/clock' else ReliabilityPolicy.RELIABLE)
        name = topic.lstrip('/')
        self.received[name] = []
        self.probe.create_subscription(msg_type, topic,
                                       lambda m, n=name: self.received[n].append(m), qos)

    def publisher(self, msg_type, topic):
        """A reliable publisher on the probe, returned once sim_node has matched it."""
        pub = self.probe.create_publisher(msg_type, topic, 10)
        self.spin_until(lambda: pub.get_subscription_count() > 0, step=False)
        return pub

    def wait_for_discovery(self):
        """Spin (without stepping the sim) until every output topic reaches the probe."""
        pubs = [p for t, p in self.node.pubs.items()]
        self.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs), step=False)

    def spin_until(self, predicate, timeout=DEADLINE_S, step=True):
        """Run the node's loop (or just the executor) until predicate() or fail at timeout."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise AssertionError(f'condition not reached within {timeout} s')
            if step:
                self.node.spin_once(self.executor, max_wait=0.01)
            else:
                self.executor.spin_once(timeout_sec=0.01)

    def drain(self):
        """With the sim paused, serve the probe until it holds every step's outputs."""
        self.spin_until(lambda: len(self.received['refuel/transfer']) == self.node.steps + 1
                        and len(self.received['refuel/mass_properties']) == self.node.steps + 1,
                        step=False)

    def call(self, srv_type, name, request):
        """Call a service of the node from the probe and return the response."""
        client = self.probe.create_client(srv_type, name)
        self.spin_until(client.service_is_ready, step=False)
        future = client.call_async(request)
        self.spin_until(future.done, step=False)
        return future.result()

    def answering(self, pub, torque_of, on_answer=None):
        """A scripted controller for spin_until: answers each new angular_velocity stamp once,
        on pub, with torque_of(stamp_ns) (stack frame, same stamp); on_answer(n) after the
        n-th answer. Returns the predicate-side callable (it returns None)."""
        return self.answering_with(pub, lambda ns: vector_stamped('stack', *torque_of(ns), ns),
                                   on_answer)

    def answering_with(self, pub, message_of, on_answer=None):
        """As ``answering``, publishing message_of(stamp_ns) (any message type)."""
        answered = set()

        def answer():
            for msg in self.received['refuel/angular_velocity']:
                ns = stamp(msg)
                if ns not in answered:
                    answered.add(ns)
                    pub.publish(message_of(ns))
                    if on_answer is not None:
                        on_answer(len(answered))
        return answer

    def diagnostics(self):
        """Key -> value of the latest /diagnostics status received."""
        if not self.received['diagnostics']:
            return {}
        status = self.received['diagnostics'][-1].status[0]
        return {kv.key: kv.value for kv in status.values}

    def close(self):
        self.executor.shutdown()
        self.node.close()
        self.node.destroy_node()
        self.probe.destroy_node()


def vector_stamped(frame, x, y, z, ns=0):
    """A Vector3Stamped (control torque message) with frame_id frame and stamp ns."""
    msg = Vector3Stamped()
    msg.header.frame_id = frame
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.vector.x, msg.vector.y, msg.vector.z = x, y, z
    return msg


def stamp(msg):
    """Header or Clock stamp as integer nanoseconds."""
    t = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
    return t.sec * 1_000_000_000 + t.nanosec


def finite(*values):
    return all(math.isfinite(v) for v in values)
