"""sim_node's /diagnostics (1 Hz) and status line: what the node is doing, every counter from
the start (0 until it moves), WARN while something needs a look (a transfer cut short, not one
that reached its amount), ERROR for a twin."""
import math
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..commands import ADJUSTMENTS, REJECTIONS
from ..messages import WARN, flow_status, stamp_ns
from .warnings import Recent

WHEEL_WARN_FRACTION = 0.9  # of max_speed: /diagnostics warns of a wheel near saturation


class Diagnostics:
    """Builds and publishes one node's status; keeps the last one said (last_status)."""

    def __init__(self, node):
        self.node = node
        self.recent = Recent()
        self.last_status = None
        self.restart()

    def restart(self):
        """A new run: the achieved real-time factor is measured from now."""
        self._window = (time.monotonic(), self.node.sim.t)
        self.achieved_rtf = 0.0

    def _measure_rtf(self):
        wall0, sim0 = self._window
        now = time.monotonic()
        if now - wall0 > 0.0:
            self.achieved_rtf = (self.node.sim.t - sim0) / (now - wall0)
        self._window = (now, self.node.sim.t)

    def publish(self):
        node = self.node
        self._measure_rtf()
        status = DiagnosticStatus(name=node.status_name, hardware_id=node.scenario.name)
        error, warn = self._error(), self._warnings()
        status.level = DiagnosticStatus.ERROR if error else (
            DiagnosticStatus.WARN if warn else DiagnosticStatus.OK)
        status.message = ', '.join(error + warn) if error or warn else \
            flow_status(node.sim.flow_stop_reason)[1]
        status.values = [KeyValue(key=k, value=str(v)) for k, v in self._values().items()]
        self.last_status = status  # what the node last said (tests read it, not the wire)
        msg = DiagnosticArray(status=[status])
        ns = stamp_ns(node.sim.t)
        msg.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        node.outputs.publish_diagnostics(msg, ns)
        node.recording.flush()  # at most 1 s of the recording is lost to a SIGKILL

    def _warnings(self):
        """Counted events warn while they keep happening (Recent), states while they hold."""
        node, commands = self.node, self.node.commands
        recent = self.recent.update({
            'lockstep timeouts': node.lockstep.timeouts, 'late steps': node.late_steps,
            'rejected inputs': sum(commands.rejected.values()),
            'callback errors': node.guard.count})
        stop = node.sim.flow_stop_reason
        unheard = node.inputs.unheard_publishers()
        clocks = self._clock_publishers()
        saturating = self._saturating_wheels()
        clock_topic = node.outputs.clock_topic
        return [w for w, on in (
            ('controller stale', commands.controller == 'stale'),
            ('lockstep timeouts', 'lockstep timeouts' in recent),
            ('rejected inputs', 'rejected inputs' in recent),
            (f'flow stopped: {stop}', flow_status(stop)[0] == WARN),  # not a planned finish
            ('late steps', 'late steps' in recent),
            (f'{unheard} input publisher(s) with incompatible QoS', unheard),
            ('callback errors', 'callback errors' in recent),
            (f'{clocks} publishers on {clock_topic}: time bases interleave (publish_clock:=false '
             'on all stacks but one, or remap /clock)', node.outputs.publish_clock and clocks > 1),
            ('recording stopped', node.recording.error is not None),
            (f'wheels near saturation: {", ".join(saturating)}', saturating)) if on]

    def _error(self):
        node = self.node
        twins = node.name_check.twins()
        error = [f'{twins} nodes named {node.get_fully_qualified_name()} on this domain']\
            if twins > 1 else []
        if error and not node.name_check.warned:
            node.name_check.warned = True
            node.get_logger().error(f'{error[0]}: their outputs interleave; the newer one '
                                    'should stop (rename or namespace it)')
        return error

    def _clock_publishers(self):
        return len(self.node.get_publishers_info_by_topic(self.node.outputs.clock_topic))

    def _values(self):
        node, sim, commands = self.node, self.node.sim, self.node.commands
        stop = sim.flow_stop_reason
        values = {
            'started_at_ns': node.name_check.started[0], 'instance': node.name_check.instance,
            'sim_time_s': f'{sim.t:.6f}', 'steps': node.steps,
            'real_time_factor_target': node.rtf, 'real_time_factor_achieved':
                f'{self.achieved_rtf:.3f}', 'late_steps': node.late_steps,
            'paused': node.paused, 'lockstep': node.lockstep.on,
            'lockstep_timeouts': node.lockstep.timeouts, 'controller': commands.controller,
            'flow_command_kg_s': sim.flow_command, 'flow_rate_kg_s': sim.flow_rate,
            'flow_stop_reason': stop or '', 'transferred_kg': f'{sim.transferred:.6f}',
            'clock_topic': node.outputs.clock_topic, 'clock_publishers': self._clock_publishers(),
        }
        values.update({f'fuel_{n}_kg': f'{f:.6f}' for n, f in zip(sim.tank_names, sim.fuel)})
        values.update(self._momentum_values())
        for reason in REJECTIONS:
            values[f'rejected_{reason}'] = commands.rejected[reason]
        for adjustment in ADJUSTMENTS:  # each from the start: a monitor tells 0 from missing
            values[adjustment] = commands.adjusted[adjustment]
        values.update({f'received_{k}': commands.received[k]
                       for k in ('torque', 'flow', 'wheels', 'thrusters')})
        values.update(node.inputs.events)
        values['publish_refused'] = node.outputs.publish_refused
        values['callback_errors'] = node.guard.count
        values['last_callback_error'] = node.guard.last
        values['recording_error'] = node.recording.error or ''
        return values

    def _momentum_values(self):
        """|H| of the whole system and the internal parts (line, slosh) for /diagnostics."""
        node, sim = self.node, self.node.sim
        sample = sim.sample()
        out = {'angular_momentum_nms': f'{math.hypot(*sample.angular_momentum):.9g}'}
        if sim.line is not None:
            out['line_momentum_nms'] = f'{math.hypot(*sample.line_momentum):.6g}'
        if sim.slosh is not None:
            n = sim.slosh.n
            out['slosh_peak_displacement_m'] = f'{max(map(abs, sample.slosh[:n])):.6g}'
        if node.sensors.tracker is not None:
            out['star_tracker_outages'] = node.sensors.outages
        out.update({f'effort_{k}': f'{v:.9g}' for k, v in
                    node.effort.values(wheels=sim.wheels is not None,
                                       thrusters=sim.rcs is not None).items()})
        for name, speed, torque in zip(sim.wheel_names, sample.wheel_speed, sample.wheel_torque):
            out[f'wheel_{name}_speed_rad_s'] = f'{speed:.9g}'
            out[f'wheel_{name}_torque_nm'] = f'{torque:.9g}'
        return out

    def _saturating_wheels(self):
        """Wheels beyond WHEEL_WARN_FRACTION of their max_speed."""
        node = self.node
        return [w.name for w, speed in zip(node.scenario.wheels, node.sim.wheel_speeds)
                if abs(speed) > WHEEL_WARN_FRACTION * w.max_speed]

    def log_status(self):
        node, sim = self.node, self.node.sim
        omega = sim.omega
        node.get_logger().info(
            f't = {sim.t:9.2f} s  rtf {self.achieved_rtf:6.2f}  moved '
            f'{sim.transferred:9.3f} kg  flow {sim.flow_rate:.4g} kg/s  '
            f'|w| {math.sqrt(float(omega @ omega)):.6f} rad/s'
            + ('  [paused]' if node.paused else '')
            + ('  [waiting for controller]' if node.commands.awaiting is not None
               and not node.commands.answered else ''))
