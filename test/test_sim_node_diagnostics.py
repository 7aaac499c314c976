"""sim_node's /diagnostics tell the current state: a WARN clears when its cause is over, a
lockstep controller that stopped answering is stale, each warning kind is throttled alone.
Judged on the node's own last report (SimNode.last_status), not on when a probe saw it."""
import pytest

rclpy = pytest.importorskip('rclpy')

from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402

from refuel_ros.ros.warnings import HOLD_REPORTS, Throttle  # noqa: E402
from ros_harness import vector_stamped as torque_msg  # noqa: E402

pytestmark = pytest.mark.ros


def _report(h):
    h.node._publish_diagnostics()
    status = h.node.last_status
    return status.level, status.message, {kv.key: kv.value for kv in status.values}


def test_a_late_step_warns_for_a_few_reports_then_clears(harness):
    h = harness(real_time_factor=0.0)
    assert _report(h)[0] == DiagnosticStatus.OK
    h.node.late_steps += 1  # one late step, as tick() counts it
    levels = [_report(h) for _ in range(HOLD_REPORTS + 1)]
    assert all(level == DiagnosticStatus.WARN and 'late steps' in message
               for level, message, _ in levels[:HOLD_REPORTS])
    level, message, values = levels[HOLD_REPORTS]
    assert level == DiagnosticStatus.OK and message == 'running'
    assert values['late_steps'] == '1'  # the count stays; only the warning is over


def test_lockstep_controller_that_stops_answering_is_stale_then_fresh_again(harness):
    h = harness(real_time_factor=0.0, lockstep=True, lockstep_timeout_s=0.05)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    answer = h.answering(pub, lambda ns: (0.0, 0.0, 0.0))
    h.spin_until(lambda: answer() or h.node.steps >= 5)
    assert _report(h)[2]['controller'] == 'fresh'
    h.spin_until(lambda: h.node.lockstep_timeouts >= 2)  # the controller has died
    level, message, values = _report(h)
    assert values['controller'] == 'stale' and level == DiagnosticStatus.WARN
    assert 'controller stale' in message
    steps = h.node.steps
    h.spin_until(lambda: answer() or h.node.steps >= steps + 3)  # it is back
    assert _report(h)[2]['controller'] == 'fresh'


def test_rejected_input_warning_clears_after_the_bad_publisher_stops(harness):
    h = harness(real_time_factor=0.0)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    pub.publish(torque_msg('base_link', 1.0, 0.0, 0.0))
    h.spin_until(lambda: h.node.commands.rejected['wrong_frame'] == 1)
    assert 'rejected inputs' in _report(h)[1]
    for _ in range(HOLD_REPORTS):
        level, message, values = _report(h)
    assert level == DiagnosticStatus.OK and values['rejected_wrong_frame'] == '1'


class _Lines:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


def test_each_warning_kind_has_its_own_throttle():
    lines = _Lines()
    warn = Throttle(lines, period=3600.0)
    for _ in range(100):
        warn(('torque_saturated', 'saturated'))
    warn(('wrong_frame', 'wrong frame'))
    warn(None)
    assert lines.lines == ['saturated', 'wrong frame']  # the flood did not hide the other
    warn.period = 0.0
    warn(('torque_saturated', 'saturated'))
    assert lines.lines[-1] == 'saturated (99 more like it since the last line)'


def test_a_megabyte_frame_id_is_warned_on_one_short_line(harness):
    """Issue 22: a 1 MB frame_id on refuel/control_torque was warned as a line of 1 000 133
    characters. The rejection is counted, the line names the start of what was sent."""
    from refuel_ros.ros.warnings import NOTE_CHARS
    h = harness(real_time_factor=0.0)
    lines = _Lines()
    h.node.warn.logger = lines
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    pub.publish(torque_msg('x\n' * 500_000, 1.0, 0.0, 0.0))
    h.spin_until(lambda: h.node.commands.rejected['wrong_frame'] == 1)
    assert len(lines.lines) == 1 and len(lines.lines[0]) <= NOTE_CHARS
    assert "got 'x\\nx\\n" in lines.lines[0] and lines.lines[0].endswith('…')


def test_saturation_is_logged_and_counted(harness):
    h = harness(real_time_factor=0.0, max_control_torque=1.0)
    pub = h.publisher(Vector3Stamped, 'refuel/control_torque')
    pub.publish(torque_msg('stack', 3.0, 0.0, 4.0))
    h.spin_until(lambda: h.node.commands.adjusted['torque_saturated'] == 1)
    kinds = h.node.warn.last
    assert 'torque_saturated' in kinds
    start = h.node.steps
    h.spin_until(lambda: h.node.steps > start + 1)
    h.spin_until(lambda: len(h.received['refuel/torque/control']) > start + 1, step=False)
    applied = h.received['refuel/torque/control'][-1].wrench.torque
    assert (applied.x, applied.y, applied.z) == pytest.approx((0.6, 0.0, 0.8), abs=1e-15)


@pytest.mark.ros
def test_diagnostics_report_control_effort_and_wheels(harness):
    """The effort figures accumulate per step from the held commands: a constant ideal torque
    gives ∫|τ| dt = |τ| t exactly."""
    h = harness(scenario='oe_astro_nextsat_gnc', real_time_factor=0.0, duration_s=0.5)
    h.node.sim.set_control_torque((0.3, 0.4, 0.0))
    h.spin_until(lambda: h.node.done)
    h.node._publish_diagnostics()
    values = {kv.key: kv.value for kv in h.node.last_status.values}
    assert float(values['effort_torque_integral_nms']) == pytest.approx(0.5 * 0.5, rel=1e-12)
    assert float(values['effort_peak_wheel_momentum_nms']) >= 0.0
    assert float(values['effort_wheel_energy_j']) == 0.0
    assert 'wheel_rw1_speed_rad_s' in values and 'star_tracker_outages' in values


def test_every_counter_is_on_the_first_report_at_zero(harness):
    """Issue 22: torque_saturated, flow_clamped, wheel_torque_saturated and the thruster
    counters appeared only once they moved, so a monitor could not tell 0 from missing."""
    import re
    from pathlib import Path
    from refuel_ros import commands
    source = Path(commands.__file__).read_text()
    counted = set(re.findall(r"adjusted\['(\w+)'\] \+= 1", source))  # every counter written
    assert {'torque_saturated', 'flow_clamped', 'wheel_torque_saturated',
            'thruster_on_time_clamped', 'thruster_below_min_on'} <= counted
    h = harness(real_time_factor=0.0, scenario='oe_astro_nextsat_gnc')
    values = _report(h)[2]
    assert {name: values.get(name) for name in counted} == {name: '0' for name in counted}
    assert values['rejected_negative_on_time'] == '0'
