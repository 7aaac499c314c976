"""sim_node's state topics are volatile: a late subscriber (ros2 topic echo, a controller)
starts at the present, not at a history 10 s old; a recorder started first has the run from
step 0 because the node holds step 0 until it matched (wait_for_subscribers), not because
every subscriber is handed the past (issue 25)."""
import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import QuaternionStamped  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from refuel_ros.ros.sim_node import SimNode  # noqa: E402

pytestmark = pytest.mark.ros


def _spin(executor, sim, predicate, ticks=20000):
    """Tick the node and serve callbacks until predicate(); bounded by ticks, not by time."""
    for _ in range(ticks):
        if predicate():
            return
        wait = sim.tick()
        executor.spin_once(timeout_sec=min(wait, 0.01))
    assert predicate(), 'not reached'


def _echo_qos(sim, topic):
    """The QoS `ros2 topic echo` chooses (ros2cli echo.choose_qos: reliable and
    transient_local where every publisher offers them), on its default depth of 5."""
    offered = sim.get_publishers_info_by_topic(topic)[0].qos_profile
    return QoSProfile(depth=5, reliability=offered.reliability, durability=offered.durability)


def test_a_late_subscriber_gets_the_present_not_the_past(ros_context):
    executor = SingleThreadedExecutor(context=ros_context)
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('real_time_factor', value=0.0), Parameter('name_check_s', value=0.0)])
    executor.add_node(sim)
    _spin(executor, sim, lambda: sim.steps >= 500)  # 5 s of sim time published
    qos = _echo_qos(sim, '/refuel/attitude')
    assert qos.durability == DurabilityPolicy.VOLATILE
    assert qos.reliability == ReliabilityPolicy.RELIABLE
    got = []
    probe = rclpy.create_node('echo', context=ros_context)
    probe.create_subscription(QuaternionStamped, '/refuel/attitude', got.append, qos)
    executor.add_node(probe)
    _spin(executor, sim, lambda: probe.count_publishers('/refuel/attitude') > 0
          and sim.pubs['refuel/attitude'].get_subscription_count() > 0)
    joined = sim.steps
    _spin(executor, sim, lambda: len(got) >= 3)
    first = got[0].header.stamp.sec + got[0].header.stamp.nanosec * 1e-9
    assert first >= joined * sim.dt - 1e-9  # published after it joined: not step 0's history
    probe.destroy_node()
    sim.close()
    sim.destroy_node()
    executor.shutdown()


def test_step_0_is_held_unpublished_until_every_state_topic_has_its_subscriber(ros_context):
    executor = SingleThreadedExecutor(context=ros_context)
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('real_time_factor', value=0.0), Parameter('name_check_s', value=0.0),
        Parameter('wait_for_subscribers', value=1)])
    executor.add_node(sim)
    for _ in range(200):  # no subscriber: the node holds, by its own state
        executor.spin_once(timeout_sec=min(sim.tick(), 0.001))
    assert sim.steps == 0 and sim.first is not None
    assert all(pub.get_subscription_count() == 0 for pub in sim.outputs.all())
    probe = rclpy.create_node('recorder_stand_in', context=ros_context)
    got = {}
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    for pub in sim.outputs.all():  # one subscriber on every state topic, as a recorder has
        topic = pub.topic_name
        got[topic] = []
        probe.create_subscription(pub.msg_type, topic, got[topic].append, qos)
    executor.add_node(probe)
    attitude = got['/refuel/attitude']
    _spin(executor, sim, lambda: len(attitude) >= 10)
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in attitude]
    assert stamps[0] == 0 and stamps == sorted(stamps)  # from step 0, in order
    assert stamps[9] == round(9 * sim.dt * 1e9)  # no step missing
    probe.destroy_node()
    sim.close()
    sim.destroy_node()
    executor.shutdown()
