"""sim_node over real DDS: topics, stamps, inputs, bad inputs, lockstep, services, params."""
import math

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from std_msgs.msg import Float64  # noqa: E402
from std_srvs.srv import SetBool, Trigger  # noqa: E402

from refuel_ros.simulation import Simulator  # noqa: E402
from refuel_ros.messages import TYPES, output_topics  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402

from ros_harness import Harness, finite, stamp  # noqa: E402
from ros_harness import vector_stamped as torque_msg  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def still_scenario(tmp_path):
    """No orbit, no flow, at rest: ω(t) = I⁻¹ τ t exactly for a torque on a principal axis."""
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data.pop('orbit')
    data.pop('environment')
    data['attitude'] = {'frame': 'eci', 'angular_velocity': [0.0, 0.0, 0.0]}
    data['transfer']['rate'] = 0.0
    path = tmp_path / 'still.yaml'
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_every_topic_has_documented_type_and_stamps_equal_clock(harness):
    h = harness(real_time_factor=0.0, duration_s=0.5)
    h.wait_for_discovery()
    topics = [t.lstrip('/') for t in output_topics(h.node.torque_sources)]
    h.spin_until(lambda: h.node.done and all(len(h.received[t]) == 51 for t in topics))
    names = dict(h.probe.get_topic_names_and_types())
    for topic, msgtype in output_topics(h.node.torque_sources).items():
        full = topic if topic.startswith('/') else '/' + topic
        assert names[full] == [msgtype], topic
    clocks = [stamp(m) for m in h.received['clock']]
    assert clocks == [round(k * 0.01e9) for k in range(51)]
    headerless = ('/clock', 'clock', 'diagnostics', 'refuel/transfer', 'refuel/energy')
    for topic in output_topics(h.node.torque_sources):
        if topic not in headerless:  # Float64MultiArray has no header
            assert [stamp(m) for m in h.received[topic]] == clocks, topic
    frames = {t: {m.header.frame_id for m in h.received[t]} for t in h.received if
              t not in headerless}
    assert frames['refuel/angular_momentum'] == {'eci'}
    assert h.received['refuel/energy'][0].layout.dim[0].label == (
        'kinetic_energy_j,rotational_energy_j,slosh_potential_energy_j')
    assert frames['refuel/attitude'] == {'eci'} and frames['refuel/angular_velocity'] == {'stack'}
    assert frames['refuel/euler_321'] == {'lvlh'} and frames['refuel/mass_properties'] == {'stack'}
    assert frames['refuel/torque/total'] == {'stack_com'}
    assert h.received['refuel/odometry'][0].child_frame_id == 'stack'
    assert 'std_msgs/msg/Float64MultiArray' == TYPES['refuel/transfer']
    assert h.received['refuel/transfer'][0].layout.dim[0].label.startswith('donor_fuel_kg')


def test_constant_control_torque_changes_rate_as_inverse_inertia_predicts(harness,
                                                                          still_scenario):
    h = harness(scenario=still_scenario, real_time_factor=0.0, control_timeout_s=0.0)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    h.node.paused = True
    pub.publish(torque_msg('stack', 0.0, 0.5, 0.0))
    h.spin_until(lambda: h.node.commands.controller == 'fresh', step=False)
    h.node.paused = False
    start_t, start_w = h.node.sim.t, h.node.sim.omega
    h.spin_until(lambda: h.node.sim.t >= start_t + 2.0 - 1e-9)
    inertia = np.array(h.node.sim.sample().inertia)
    expected = start_w + np.linalg.solve(inertia, [0.0, 0.5, 0.0]) * (h.node.sim.t - start_t)
    np.testing.assert_allclose(h.node.sim.omega, expected, rtol=1e-9, atol=1e-15)
    h.spin_until(lambda: any(m.wrench.torque.y == 0.5
                             for m in h.received['refuel/torque/control']))


def test_flow_command_moves_mass_as_the_mass_model_predicts(harness):
    h = harness(real_time_factor=0.0)
    pub = h.publisher(Float64, 'refuel/flow_rate_cmd')
    pub.publish(Float64(data=0.04))
    h.spin_until(lambda: h.node.sim.flow_command == 0.04)
    h.spin_until(lambda: h.node.sim.transferred > 0.5)
    h.node.paused = True
    h.drain()
    model = Simulator(load_scenario('oe_astro_nextsat')).model
    donor, receiver, rate, moved = h.received['refuel/transfer'][-1].data
    props = model.properties([donor, receiver])
    msg = h.received['refuel/mass_properties'][-1].inertia
    assert moved == h.node.sim.transferred
    assert rate == 0.04
    assert msg.com.x == pytest.approx(props.com[0], rel=1e-12)
    assert msg.iyy == pytest.approx(props.inertia[1, 1], rel=1e-12)
    assert donor + receiver == pytest.approx(278.0, rel=1e-14)


def test_stale_control_torque_drops_to_zero(harness):
    """Judged on the node's published torque/control stream (stamps are sim time), not on
    when the test looked: the first zero torque is the first step older than the timeout."""
    h = harness(real_time_factor=0.0, control_timeout_s=0.5)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    pub.publish(torque_msg('stack', 1.0, 0.0, 0.0))
    h.spin_until(lambda: h.node.commands.controller == 'fresh')
    received_at = h.node.commands.received_at
    assert h.node.sim.control_torque == (1.0, 0.0, 0.0)
    h.spin_until(lambda: h.node.commands.controller == 'stale')
    assert h.node.sim.control_torque == (0.0, 0.0, 0.0)
    h.node.paused = True
    h.spin_until(lambda: len(h.received['refuel/torque/control']) == h.node.steps + 1,
                 step=False)
    applied = [(stamp(m) / 1e9, m.wrench.torque.x) for m in h.received['refuel/torque/control']]
    held = [t for t, x in applied if x == 1.0]
    dropped = [t for t, x in applied if x == 0.0 and t > held[0]]
    dt = h.node.dt
    assert dropped[0] - held[-1] == pytest.approx(dt, abs=1e-9)
    assert 0.5 - 1e-9 <= dropped[0] - dt - received_at <= 0.5 + dt + 1e-9


@pytest.mark.parametrize('send, counter', [
    (lambda p, f: p.publish(torque_msg('stack', math.nan, 0.0, 0.0)),
     'rejected_non_finite_torque'),
    (lambda p, f: p.publish(torque_msg('stack', 0.0, math.inf, 0.0)),
     'rejected_non_finite_torque'),
    (lambda p, f: p.publish(torque_msg('base_link', 1.0, 0.0, 0.0)), 'rejected_wrong_frame'),
    (lambda p, f: p.publish(torque_msg('stack', 1e9, 0.0, 0.0)), 'torque_saturated'),
    (lambda p, f: f.publish(Float64(data=math.nan)), 'rejected_non_finite_flow'),
    (lambda p, f: f.publish(Float64(data=1e6)), 'flow_clamped'),
])
def test_bad_input_is_counted_and_state_stays_finite(harness, send, counter):
    h = harness(real_time_factor=0.0)
    torque = h.publisher(Vector3Stamped, 'refuel/control_torque')
    flow = h.publisher(Float64, 'refuel/flow_rate_cmd')
    send(torque, flow)
    h.spin_until(lambda: h.node.commands.rejected[counter.replace('rejected_', '')] +
                 h.node.commands.adjusted[counter] > 0)
    h.spin_until(lambda: h.diagnostics().get(counter, '0') == '1', timeout=5.0)
    start = h.node.sim.t
    h.spin_until(lambda: h.node.sim.t > start + 1.0)
    s = h.node.sim.sample()
    assert finite(*s.quaternion, *s.omega, *s.torques['total'], s.flow_rate)
    assert np.linalg.norm(s.torques['control']) <= 10.0 + 1e-12
    assert s.flow_rate <= 0.05


def test_full_receiver_stops_flow_and_diagnostics_say_so(harness, tmp_path):
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    # receiver (45 kg, 26 in it) fills first, in 38 s of sim time: 380 steps, not 3 800, so
    # that a loaded machine reaches it well within the deadline
    data['transfer'].update(rate=0.5, max_rate=0.5, amount=300.0)
    path = tmp_path / 'fill.yaml'
    path.write_text(yaml.safe_dump(data))
    h = harness(scenario=str(path), real_time_factor=0.0, rate_hz=10.0)
    h.spin_until(lambda: h.node.sim.flow_stop_reason == 'receiver full', timeout=30.0)
    assert h.node.sim.fuel[1] == 45.0
    h.spin_until(lambda: h.diagnostics().get('flow_stop_reason') == 'receiver full')


def _lockstep_run(h, steps=50):
    """A scripted controller: answer step k with a torque that depends on k."""
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    answer = h.answering(pub, lambda ns: (0.01 * math.sin(ns / 1e7), 0.02, -0.005 * ns / 1e7))
    h.spin_until(lambda: answer() or h.node.steps >= steps)
    return [(stamp(m), m.vector.x, m.vector.y, m.vector.z)
            for m in h.received['refuel/angular_velocity']][:steps]


def test_lockstep_runs_are_bit_identical(ros_context):
    runs = []
    for _ in range(2):
        h = Harness(ros_context, real_time_factor=0.0, lockstep=True)
        try:
            runs.append((_lockstep_run(h), h.node.sim.omega.tolist(), h.node.sim.t))
            assert h.node.lockstep_timeouts == 0
        finally:
            h.close()
    assert runs[0] == runs[1]
    assert runs[0][2] == pytest.approx(0.5, abs=1e-12)


def test_lockstep_holds_until_first_answer_then_does_not_deadlock(harness):
    h = harness(real_time_factor=0.0, lockstep=True, lockstep_timeout_s=0.05)
    h.wait_for_discovery()
    for _ in range(20):
        h.node.spin_once(h.executor, max_wait=0.01)
    assert h.node.steps == 0  # no controller yet: held at the first step
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    pub.publish(torque_msg('stack', 0.0, 0.0, 0.0, 0))
    h.spin_until(lambda: h.node.steps >= 5)  # the controller then goes silent
    assert h.node.lockstep_timeouts >= 4
    assert h.node.sim.t == pytest.approx(0.01 * h.node.steps, abs=1e-12)


def test_pause_step_and_reset_services(harness):
    h = harness(real_time_factor=0.0)
    assert h.call(SetBool, 'refuel/pause', SetBool.Request(data=True)).success
    assert h.call(Trigger, 'refuel/step', Trigger.Request()).success
    t_paused = h.node.sim.t
    for _ in range(50):
        h.node.spin_once(h.executor, max_wait=0.005)
    assert h.node.sim.t == t_paused
    response = h.call(Trigger, 'refuel/step', Trigger.Request())
    assert response.success and h.node.sim.t == pytest.approx(t_paused + 0.01, abs=1e-12)
    assert h.call(SetBool, 'refuel/pause', SetBool.Request(data=False)).message == 'running'
    h.spin_until(lambda: h.node.sim.t > t_paused + 0.5)
    assert not h.call(Trigger, 'refuel/step', Trigger.Request()).success
    assert h.call(Trigger, 'refuel/reset', Trigger.Request()).success
    assert h.node.sim.t < 0.1 and h.node.sim.transferred < 0.001


def test_a_reset_while_paused_stays_paused(harness):
    """Issue 22: refuel/reset while paused resumed the run, unasked."""
    h = harness(real_time_factor=0.0)
    h.spin_until(lambda: h.node.steps >= 20)
    assert h.call(SetBool, 'refuel/pause', SetBool.Request(data=True)).success
    response = h.call(Trigger, 'refuel/reset', Trigger.Request())
    assert response.success and response.message.endswith('still paused')
    for _ in range(50):
        h.node.spin_once(h.executor, max_wait=0.005)
    assert h.node.paused and h.node.steps == 0 and h.node.sim.t == 0.0
    assert h.call(Trigger, 'refuel/step', Trigger.Request()).success  # and steps as paused
    assert h.node.steps == 1


def test_parameter_overrides_from_cli_and_params_file(ros_context, tmp_path):
    params = tmp_path / 'params.yaml'
    params.write_text(yaml.safe_dump({'sim_node': {'ros__parameters': {
        'rate_hz': 20.0, 'scenario': 'trmm_55'}}}))
    h = Harness(ros_context, args=['--ros-args', '--params-file', str(params),
                                   '-p', 'max_control_torque:=3.0'])
    try:
        assert h.node.dt == pytest.approx(0.05)
        assert h.node.scenario.name == 'trmm_55'
        assert h.node.commands.max_torque == 3.0
        result = h.node.set_parameters([rclpy.parameter.Parameter('rate_hz', value=5.0)])
        assert not result[0].successful  # read-only
        result = h.node.set_parameters([rclpy.parameter.Parameter('real_time_factor',
                                                                  value=2.0)])
        assert result[0].successful and h.node.rtf == 2.0
    finally:
        h.close()


def test_live_integer_sets_a_double_parameter_over_the_service(harness):
    """What `ros2 param set /sim_node real_time_factor 5` sends: an INTEGER value."""
    from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    h = harness()
    request = SetParameters.Request(parameters=[ParameterMsg(
        name='real_time_factor',
        value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=5))])
    result = h.call(SetParameters, '/sim_node/set_parameters', request).results[0]
    assert result.successful, result.reason
    assert h.node.rtf == 5.0 and isinstance(h.node.rtf, float)
    assert h.node.get_parameter('real_time_factor').value == 5.0
    request.parameters[0].value.integer_value = 5000  # out of range stays refused
    result = h.call(SetParameters, '/sim_node/set_parameters', request).results[0]
    assert not result.successful and h.node.rtf == 5.0


def test_default_params_file_matches_declared_defaults():
    from refuel_ros.resources import config_path
    from refuel_ros.ros.sim_node import PARAMETERS
    values = yaml.safe_load(config_path('sim_node.yaml').read_text())['sim_node']
    assert values['ros__parameters'] == {k: v for k, (v, _) in PARAMETERS.items()}
