"""Two stacks on one domain, as README 'Namespaces' describes: __ns moves the refuel/* topics
and services, not /clock or /diagnostics. One stack owns /clock (publish_clock:=false on the
other) or a remap gives each its own; two /clock publishers are a WARN on both."""
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from refuel_ros.ros.sim_node import SimNode  # noqa: E402
from ros_harness import stamp  # noqa: E402

pytestmark = pytest.mark.ros
DEADLINE = 30.0


class Stacks:
    def __init__(self, context, *configs):
        self.nodes = [SimNode(context=context, cli_args=['--ros-args', *args],
                              parameter_overrides=[Parameter('name_check_s', value=0.0),
                                                   Parameter('real_time_factor', value=0.0),
                                                   *[Parameter(k, value=v)
                                                     for k, v in params.items()]])
                      for args, params in configs]
        self.probe = Node('probe', context=context)
        self.executor = SingleThreadedExecutor(context=context)
        for node in self.nodes + [self.probe]:
            self.executor.add_node(node)
        self.clocks = {}

    def listen_clock(self, topic):
        self.clocks[topic] = []
        self.probe.create_subscription(
            Clock, topic, lambda m: self.clocks[topic].append(stamp(m)),
            QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE))

    def run(self, predicate):
        import time
        deadline = time.monotonic() + DEADLINE
        while not predicate():
            assert time.monotonic() < deadline, 'not reached in time'
            for node in self.nodes:
                node.spin_once(self.executor, max_wait=0.005)

    def close(self):
        self.executor.shutdown()
        for node in self.nodes:
            node.close()
            node.destroy_node()
        self.probe.destroy_node()


def test_ns_moves_refuel_topics_and_services_but_not_clock_or_diagnostics(ros_context):
    stacks = Stacks(ros_context, (['-r', '__ns:=/stack1'], {}),
                    (['-r', '__ns:=/stack2'], {'publish_clock': False}))
    try:
        one, two = stacks.nodes
        assert one.pubs['refuel/attitude'].topic_name == '/stack1/refuel/attitude'
        assert two.pubs['refuel/attitude'].topic_name == '/stack2/refuel/attitude'
        assert one.pubs['/clock'].topic_name == '/clock'
        assert '/clock' not in two.pubs  # publish_clock:=false: no publisher at all
        assert one.outputs.diagnostics_pub.topic_name == two.outputs.diagnostics_pub.topic_name \
            == '/diagnostics'
        assert one.status_name == 'refuel_ros: /stack1/sim_node'
        assert two.status_name == 'refuel_ros: /stack2/sim_node'
        services = dict(one.get_service_names_and_types_by_node('sim_node', '/stack1'))
        assert '/stack1/refuel/reset' in services
        stacks.listen_clock('/clock')
        stacks.run(lambda: one.pubs['/clock'].get_subscription_count() > 0)
        stacks.run(lambda: one.steps > 50 and two.steps > 50 and stacks.clocks['/clock']
                   and stacks.clocks['/clock'][-1] >= 40 * 10_000_000)
        times = stacks.clocks['/clock']
        assert times == sorted(times)  # one time base: stack1's alone
        assert len(one.get_publishers_info_by_topic('/clock')) == 1
        one._publish_diagnostics()
        assert 'clock' not in one.last_status.message
    finally:
        stacks.close()


def test_a_remap_gives_each_stack_its_own_clock(ros_context):
    stacks = Stacks(ros_context, (['-r', '__ns:=/stack1'], {}),
                    (['-r', '__ns:=/stack2', '-r', '/clock:=/stack2/clock'], {}))
    try:
        one, two = stacks.nodes
        assert two.pubs['/clock'].topic_name == '/stack2/clock'
        stacks.listen_clock('/clock')
        stacks.listen_clock('/stack2/clock')
        stacks.run(lambda: two.pubs['/clock'].get_subscription_count() > 0
                   and one.pubs['/clock'].get_subscription_count() > 0)
        two.paused = True  # stack2 holds: its clock stops, stack1's goes on
        stacks.run(lambda: one.steps > 60 and len(stacks.clocks['/clock']) > 30)
        assert stacks.clocks['/clock'] == sorted(stacks.clocks['/clock'])
        assert max(stacks.clocks['/stack2/clock'], default=0) <= two.sim.t * 1e9 + 1
    finally:
        stacks.close()


def test_two_clock_publishers_are_a_warning_on_both(ros_context):
    stacks = Stacks(ros_context, (['-r', '__ns:=/stack1'], {}), (['-r', '__ns:=/stack2'], {}))
    try:
        one, two = stacks.nodes
        stacks.run(lambda: len(one.get_publishers_info_by_topic('/clock')) == 2)
        for node in (one, two):
            node._publish_diagnostics()
            assert '2 publishers on /clock' in node.last_status.message
            values = {kv.key: kv.value for kv in node.last_status.values}
            assert values['clock_publishers'] == '2'
    finally:
        stacks.close()
