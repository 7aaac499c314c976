"""sim_node against hostile peers over real DDS: extreme torques, a fuzz of inputs, a callback
that raises, and parameter changes from anyone on the domain."""
import math
import random

import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402

from ros_harness import finite  # noqa: E402
from ros_harness import vector_stamped as torque_msg  # noqa: E402
from test_input_extremes import EXTREMES, _magnitude  # noqa: E402

pytestmark = pytest.mark.ros


def _norm(v):
    """|v|, inf when it exceeds the largest float (1e308 * sqrt(3) does)."""
    big = max(abs(c) for c in v)
    return 0.0 if big == 0.0 else big * math.sqrt(sum((c / big) ** 2 for c in v))


def test_extreme_torques_are_saturated_at_the_limit_and_the_node_steps_on(harness):
    h = harness(real_time_factor=0.0, max_control_torque=10.0, control_timeout_s=0.0)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    for k, values in enumerate(EXTREMES, start=1):
        pub.publish(torque_msg('stack', *values))
        h.spin_until(lambda k=k: h.node.commands.received['torque'] == k)
        assert _same_direction(h.node.sim.control_torque, values), values
        applied = h.node.sim.control_torque
        if _norm(values) > 10.0:
            assert _norm(applied) == pytest.approx(10.0, rel=1e-14), values
        assert finite(*applied) and finite(*h.node.sim.omega)
    start = h.node.steps
    h.spin_until(lambda: h.node.steps > start + 50)
    assert h.node.guard.count == 0
    assert all(finite(m.vector.x, m.vector.y, m.vector.z)
               for m in h.received['refuel/angular_velocity'])


def _unit(v):
    """v / |v| without overflow (scaled by its largest component first)."""
    big = max(abs(c) for c in v)
    scaled = [c / big for c in v]
    length = math.sqrt(sum(c * c for c in scaled))
    return [c / length for c in scaled]


def _same_direction(applied, sent):
    """applied is sent scaled by a positive factor (or both are zero)."""
    if max(abs(c) for c in sent) == 0.0:
        return max(abs(c) for c in applied) == 0.0
    return all(abs(x - y) < 1e-12 for x, y in zip(_unit(applied), _unit(sent)))


def test_fuzzed_topic_inputs_never_stop_the_node_or_the_state(harness):
    """Random finite and non-finite triples and flow commands across magnitudes, published as
    fast as the probe can; the node keeps stepping and every published state is finite."""
    rng = random.Random(3)
    h = harness(real_time_factor=0.0, max_control_torque=10.0)
    torque = h.publisher(Vector3Stamped, 'refuel/control_torque')
    flow = h.publisher(Float64, 'refuel/flow_rate_cmd')
    for k in range(300):
        torque.publish(torque_msg(rng.choice(['stack', 'stack_com', 'base_link', '']),
                                  *(_magnitude(rng) for _ in range(3))))
        flow.publish(Float64(data=_magnitude(rng)))
        h.node.spin_once(h.executor, max_wait=0.0)
    start = h.node.steps
    h.spin_until(lambda: h.node.steps > start + 100)
    counted = sum(h.node.commands.rejected.values()) + sum(h.node.commands.adjusted.values())
    assert counted > 0 and h.node.guard.count == 0
    for msg in h.received['refuel/angular_velocity']:
        assert finite(msg.vector.x, msg.vector.y, msg.vector.z)
    assert _norm(h.node.sim.control_torque) <= 10.0 * (1 + 1e-15)
    assert finite(h.node.sim.transferred, *h.node.sim.quaternion)


def test_an_unexpected_error_in_a_callback_is_logged_counted_and_survived(harness):
    h = harness(real_time_factor=0.0)
    flow = h.publisher(Float64, 'refuel/flow_rate_cmd')

    def broken(rate):
        raise ZeroDivisionError('injected')
    h.node.commands.flow = broken
    flow.publish(Float64(data=0.1))
    h.spin_until(lambda: h.node.guard.count == 1)
    start = h.node.steps
    h.spin_until(lambda: h.node.steps > start + 20)
    h.spin_until(lambda: h.diagnostics().get('callback_errors') == '1')
    assert 'ZeroDivisionError: injected' in h.diagnostics()['last_callback_error']
    assert 'callback errors' in h.received['diagnostics'][-1].status[0].message


def test_safety_limit_is_read_only_unless_allowed_at_launch(harness):
    h = harness(real_time_factor=0.0, max_control_torque=10.0)
    result = h.node.set_parameters([Parameter('max_control_torque', value=1e6)])
    assert not result[0].successful and h.node.commands.max_torque == 10.0
    result = h.node.set_parameters([Parameter('use_sim_time', value=True)])
    assert not result[0].successful and 'produces sim time' in result[0].reason
    allowed = harness(real_time_factor=0.0, allow_live_limits=True, max_control_torque=10.0)
    result = allowed.node.set_parameters([Parameter('max_control_torque', value=2.0)])
    assert result[0].successful and allowed.node.commands.max_torque == 2.0


def test_extreme_answers_in_lockstep_are_saturated_and_the_run_goes_on(harness):
    h = harness(real_time_factor=0.0, lockstep=True, max_control_torque=10.0)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    h.wait_for_discovery()
    answer = h.answering(pub, lambda ns: EXTREMES[(ns // 10_000_000) % len(EXTREMES)])
    h.spin_until(lambda: answer() or h.node.steps >= 3 * len(EXTREMES))
    assert h.node.lockstep_timeouts == 0 and h.node.guard.count == 0
    assert h.node.commands.adjusted['torque_saturated'] > 0
    assert finite(*h.node.sim.omega, *h.node.sim.quaternion)


def test_a_controller_whose_qos_cannot_match_is_a_diagnostic(harness):
    """A best-effort publisher never reaches sim_node's reliable subscription: the middleware
    says so (incompatible QoS event), and /diagnostics carries it as a WARN."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    h = harness(real_time_factor=0.0)
    h.probe.create_publisher(Vector3Stamped, 'refuel/control_torque', QoSProfile(
        depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    h.spin_until(lambda: h.node.input_events['incompatible_qos'] > 0)
    h.spin_until(lambda: h.diagnostics().get('incompatible_qos', '0') != '0')
    status = h.received['diagnostics'][-1].status[0]
    assert 'incompatible QoS' in status.message and status.level == b'\x01'


def test_a_reset_during_a_recording_is_marked_and_resim_says_so(harness, tmp_path):
    """A reset starts the log's time base again; resim used to report a deviation of 1e3
    for such a log. Now the log marks each reset and resim refuses it in one line."""
    from std_srvs.srv import Trigger

    from refuel_ros.errors import RefuelError
    from refuel_ros.log import BagReader
    from refuel_ros.resim import resimulate
    log = tmp_path / 'rec'
    h = harness(real_time_factor=0.0, record=str(log))
    h.spin_until(lambda: h.node.sim.t > 0.5)
    assert h.call(Trigger, 'refuel/reset', Trigger.Request()).success
    h.spin_until(lambda: h.node.sim.t > 0.2)
    h.node.close()
    assert 'refuel_ros_reset_1' in BagReader(log).metadata
    with pytest.raises(RefuelError, match=r'refuel/reset was called 1 time\(s\)'):
        resimulate(log)


def test_a_sample_the_middleware_refuses_is_counted_and_the_run_goes_on(harness):
    """Fast DDS refuses a sample once a frozen reliable reader has filled the history
    (RCLError 'cannot publish data', seen with a SIGSTOPped recorder): the node counts it on
    /diagnostics, warns, and keeps stepping instead of dying with an internal error."""
    from rclpy._rclpy_pybind11 import RCLError
    h = harness(real_time_factor=0.0, duration_s=0.2)
    refused = []

    def refuse(msg):
        refused.append(msg)
        raise RCLError('Failed to publish: cannot publish data')
    h.node.pubs['refuel/attitude'].publish = refuse
    h.spin_until(lambda: h.node.done)
    assert h.node.steps == 20 and len(refused) == 20
    h.node._publish_diagnostics()
    values = {kv.key: kv.value for kv in h.node.last_status.values}
    assert values['publish_refused'] == '20'
