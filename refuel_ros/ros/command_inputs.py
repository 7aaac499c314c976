"""sim_node's inputs: the command subscriptions, each message recorded as it came and handed
to the input rules (commands.py), and the QoS events of the subscriptions."""
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.qos import ReliabilityPolicy

from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from ..messages import CONTROL_TORQUE, FLOW_RATE_CMD, THRUSTER_CMD, WHEEL_CMD, stamp_ns

INPUTS = (CONTROL_TORQUE, FLOW_RATE_CMD, WHEEL_CMD, THRUSTER_CMD)


def _stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class CommandInputs:
    """Subscriptions (topic -> Subscription) and their event counts."""

    def __init__(self, node):
        self.node = node
        self.events = {'incompatible_qos': 0, 'messages_lost': 0}
        guard = node.guard
        events = SubscriptionEventCallbacks(
            incompatible_qos=guard(self._on_incompatible_qos),
            message_lost=guard(self._on_message_lost))
        kinds = {CONTROL_TORQUE: (Vector3Stamped, self.on_control_torque),
                 FLOW_RATE_CMD: (Float64, self.on_flow_rate),
                 WHEEL_CMD: (JointState, self.on_wheel_cmd),
                 THRUSTER_CMD: (JointState, self.on_thruster_cmd)}
        self.subscriptions = {
            topic: node.create_subscription(msg_type, topic, guard(callback), 10,
                                            event_callbacks=events)
            for topic, (msg_type, callback) in kinds.items()}

    def _record(self, topic, msg):
        node = self.node
        node.recording.write(node.resolve_topic_name(topic), stamp_ns(node.sim.t), msg)

    def on_control_torque(self, msg):
        self._record(CONTROL_TORQUE, msg)
        self.node.warn(self.node.commands.torque(
            msg.header.frame_id, (msg.vector.x, msg.vector.y, msg.vector.z), _stamp(msg)))

    def on_wheel_cmd(self, msg):
        self._record(WHEEL_CMD, msg)
        self.node.warn(self.node.commands.wheel_torques(msg.name, msg.effort, _stamp(msg)))

    def on_thruster_cmd(self, msg):
        self._record(THRUSTER_CMD, msg)
        self.node.warn(self.node.commands.thrusters(msg.name, msg.effort, _stamp(msg)))

    def on_flow_rate(self, msg):
        self._record(FLOW_RATE_CMD, msg)
        self.node.warn(self.node.commands.flow(msg.data))

    def _on_incompatible_qos(self, info):
        self.events['incompatible_qos'] += 1
        self.node.warn(('incompatible_qos', 'a publisher to one of our inputs offers QoS we '
                        'cannot match (e.g. best_effort against our reliable subscription): '
                        'it is not heard. Publish reliable.'))

    def _on_message_lost(self, info):
        self.events['messages_lost'] += info.total_count_change

    def unheard_publishers(self):
        """Publishers to our inputs that offer best effort: now, not ever (the QoS event
        fires once per match attempt)."""
        node = self.node
        return sum(1 for topic in INPUTS
                   for info in node.get_publishers_info_by_topic(node.resolve_topic_name(topic))
                   if info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT)
