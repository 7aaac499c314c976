"""sim_node: the docked-stack Simulator as a ROS 2 node (docs/node.md).

Run:  ros2 run refuel_ros sim_node [--ros-args -p scenario:=trmm_100 -p real_time_factor:=0]

The node is a thin adapter: it owns a Simulator, steps it at ``rate_hz`` and publishes every
output with header stamps in sim time (the value on /clock). It paces itself on the steady clock,
never on sim time, so it must not be given use_sim_time. The integration loop runs in the main
thread and spins the executor between steps (docs/design.md): this keeps a lockstep wait from
blocking the subscription that ends it.
"""
# Read top to bottom: what the node declares (parameters: ros/sim_parameters.py), what it
# builds (outputs, inputs, services, lockstep, diagnostics, recording, the twin check: one
# module each under ros/), then what it does each turn of the loop (tick, advance).
import time

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from ..actuators.thrusters import step_problem as thruster_step_problem
from ..actuators.wheels import step_problem as wheel_step_problem
from ..commands import Commands
from ..control.effort import Effort
from ..dynamics.stack import hinge_step_problem, slosh_step_problem
from ..errors import fold
from ..markers import MarkerBuilder
from ..messages import MessageBuilder
from ..scenario import load_scenario
from ..sensors.suite import SensorSuite
from ..simulation import Simulator
from .command_inputs import CommandInputs
from .lifetime import CallbackGuard, run_node
from .lockstep import Lockstep
from .node_recording import RecordingSlot
from .sim_diagnostics import Diagnostics
from .sim_parameters import (  # noqa: F401 - PARAMETERS, TOPICS, SERVICES: --help, tests
    PARAMETERS, SERVICES, TOPICS, declare_parameters, on_set_parameters)
from .sim_services import create_services
from .state_outputs import StateOutputs
from .twin_check import NameCheck  # noqa: F401 - imported from here by tests
from .types import RclpyTypes
from .warnings import Throttle

SPIN_PERIOD_S = 0.005  # running flat out, serve callbacks at least this often (wall seconds)
DESCRIPTION_CHARS = 160  # a scenario description is cut to this in the start-up line


class SimNode(Node):
    """Publishes the docked stack's state each step; takes flow and torque commands."""

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        self.guard = CallbackGuard(self)
        self.warn = Throttle(self.get_logger())
        p = declare_parameters(self)
        self.add_on_set_parameters_callback(lambda params: on_set_parameters(self, params))
        self.scenario = load_scenario(p['scenario'])
        self.status_name = f'refuel_ros: {self.get_fully_qualified_name()}'
        self.name_check = NameCheck(self, p['name_check_s'])
        self.sim = Simulator(self.scenario)
        self.dt = 1.0 / p['rate_hz']
        self._warn_about_the_step(p['rate_hz'])
        self.sensors = SensorSuite(self.scenario.sensors)
        self.effort = Effort()  # what the control cost, whoever commands (control/effort.py)
        self.rtf = p['real_time_factor']
        self.duration = p['duration_s']
        self.commands = Commands(self.sim, p['max_control_torque'], p['control_timeout_s'],
                                 p['lockstep'], step_s=self.dt)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)

        first = self.sim.sample()
        self.torque_sources = tuple(first.torques)
        self.slosh_labels = first.slosh_labels
        self.types = RclpyTypes()
        tr = self.scenario.transfer
        builder = MessageBuilder(self.types, self.scenario.tank_index(tr.source),
                                 self.scenario.tank_index(tr.target), self.torque_sources,
                                 self.slosh_labels, self.sim.wheel_names,
                                 self.sim.panel_names)
        self.recording = RecordingSlot(
            self, p['record'], self.scenario, rate_hz=p['rate_hz'], lockstep=p['lockstep'],
            integrator=f'RK4 dt={1.0 / p["rate_hz"]:g}',
            max_control_torque=p['max_control_torque'], control_timeout_s=p['control_timeout_s'])
        self.outputs = StateOutputs(self, p, builder, MarkerBuilder(self.types, self.scenario),
                                    self.recording)
        self.inputs = CommandInputs(self)
        if self.recording.active:
            self.outputs.register(self.inputs.subscriptions)
        create_services(self)
        self.lockstep = Lockstep(self, p['lockstep'], p['lockstep_timeout_s'])
        self.diagnostics = Diagnostics(self)
        self.create_timer(1.0, self.guard(self._publish_diagnostics), clock=self.steady)
        if p['status_period_s'] > 0.0:
            self.create_timer(p['status_period_s'], self.guard(self.diagnostics.log_status),
                              clock=self.steady)

        self._last_spin = 0.0
        self.reset_run_state()
        self._ticked = False
        self.paused = p['start_paused']
        self.first = first  # step 0, held until wait_for_subscribers are matched
        self.wait_for_subscribers = p['wait_for_subscribers']
        self._publish_diagnostics()  # at once: a twin learns our age without waiting 1 s
        self._say_hello(p)
        self._publish_first()

    def _warn_about_the_step(self, rate_hz):
        for problem in (slosh_step_problem(self.scenario, self.dt),
                        hinge_step_problem(self.scenario, self.dt),
                        wheel_step_problem(self.scenario.wheels, self.dt)):
            if problem:
                self.get_logger().warning(f'{problem} (raise rate_hz)')
        problem = thruster_step_problem(self.scenario.rcs, self.dt)
        if problem:
            self.get_logger().warning(f'{problem} (lower rate_hz)')
        for name, spec in (('imu', self.scenario.sensors.imu),
                           ('star_tracker', self.scenario.sensors.star_tracker)):
            if spec is not None and spec.rate_hz > rate_hz * (1.0 + 1e-9):
                self.get_logger().warning(
                    f'sensors.{name}.rate_hz {spec.rate_hz:g} is above rate_hz '
                    f'{rate_hz:g}: it reads once per step (its noise per reading stays '
                    'that of its own rate)')

    def _say_hello(self, p):
        description = fold(self.scenario.description, DESCRIPTION_CHARS)
        self.get_logger().info(
            f'scenario {self.scenario.name}: {description}; '
            f'{p["rate_hz"]:g} Hz, real_time_factor {self.rtf:g}'
            + (', lockstep' if self.lockstep.on else '')
            + (', paused until refuel/pause {data: false}' if self.paused else '')
            + (f', step 0 held until every state topic has {self.wait_for_subscribers} '
               'subscriber(s)' if self.wait_for_subscribers else '')
            + (f', recording to {p["record"]}' if self.recording.active else ''))

    # ----------------------------------------------------------------------------- the step

    def reset_run_state(self, keep_controller=False):
        self.steps = 0
        self.late_steps = 0
        self.paused = False
        self.done = False
        self.commands.reset(keep_controller)
        self.lockstep.reset()
        self.diagnostics.restart()
        self.outputs.builder.unwrap.restart()  # the new run's angles start as they are
        self.schedule_from_now()

    def schedule_from_now(self):
        self.schedule_origin = (time.monotonic(), self.steps)

    def _next_due(self):
        """Wall (monotonic) time at which the next step is due under real_time_factor."""
        wall0, step0 = self.schedule_origin
        return wall0 + (self.steps + 1 - step0) * self.dt / self.rtf

    def _publish_first(self):
        """Publish step 0 once every state topic has wait_for_subscribers matched readers
        (DDS match counts: a reliable writer then keeps every sample for them); True once
        published."""
        if self.first is None:
            return True
        need = self.wait_for_subscribers
        if need and any(pub.get_subscription_count() < need for pub in self.outputs.all()):
            return False
        if need:
            self.get_logger().info(f'every state topic has {need} subscriber(s): step 0')
        self.outputs.publish(self.first)
        self.first = None
        self.schedule_from_now()  # the run's clock starts at step 0, not at start-up
        return True

    def tick(self):
        """Do what is due now (at most one step); return seconds until something is next due."""
        now = time.monotonic()
        self.name_check.poll(now)
        if not self._publish_first():
            return 0.01
        if not self._ticked:  # the schedule starts with the loop, not with __init__ (which
            self._ticked = True  # publishes step 0 and its markers first): no late first steps
            self.schedule_from_now()
        if self.done or self.paused:
            return 0.1
        wait = self.lockstep.wait(now)
        if wait is not None:
            return wait
        if self.rtf > 0.0:
            due = self._next_due()
            if now < due:
                return due - now
            lateness = now - due
            if lateness > 0.5 * self.dt / self.rtf:
                self.late_steps += 1
            if lateness > 1.0:  # far behind (debugger, suspend): do not try to catch up
                self.schedule_from_now()
        self.advance()
        return 0.0

    def advance(self):
        """One integration step, then publish its outputs."""
        self.warn(self.commands.before_step())
        self.effort.add_step(self.sim, self.dt)
        self.sim.step(self.dt)
        self.steps += 1
        if self.sim.events and self.sim.events[-1][0] > self.sim.t - self.dt:
            t_event, reason = self.sim.events[-1]
            self.get_logger().info(f'flow stopped at t = {t_event:.3f} s: {reason}')
        self.outputs.publish(self.sim.sample())
        self.lockstep.stepped()
        if self.at_end():
            self.done = True
            self.get_logger().info(f'duration {self.duration:g} s reached')

    def at_end(self):
        return self.duration > 0.0 and self.sim.t >= self.duration - 1e-9

    # ----------------------------------------------------------------------------- reporting

    def _publish_diagnostics(self):
        self.diagnostics.publish()

    @property
    def last_status(self):
        """The last /diagnostics status this node said (tests read it, not the wire)."""
        return self.diagnostics.last_status

    @property
    def lockstep_timeouts(self):
        return self.lockstep.timeouts

    @property
    def pubs(self):
        return self.outputs.pubs

    @property
    def markers_sent(self):
        return self.outputs.markers_sent

    @property
    def input_events(self):
        return self.inputs.events

    # ----------------------------------------------------------------------------- lifetime

    def spin_once(self, executor, max_wait=0.05):
        """One turn of the loop: a step if due, then callbacks until the next thing is due.

        Building the executor's wait set costs more than a step, so when steps are due back to
        back (real_time_factor 0) callbacks are served every SPIN_PERIOD_S instead of per step.
        """
        wait = self.tick()
        now = time.monotonic()
        if wait > 0.0 or now - self._last_spin >= SPIN_PERIOD_S:
            self._last_spin = now
            executor.spin_once(timeout_sec=min(wait, max_wait))

    def close(self):
        """Let reliable subscribers (a recorder) take what was published, then finalise an
        active recording (safe to call twice, also after rclpy shut down)."""
        self.outputs.wait_for_acks()
        self.recording.close()


def _loop(node, stopping):
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stopping() and not node.done:
        node.spin_once(executor)


def main(args=None, signals=None):
    return run_node('sim_node', SimNode, _loop, args, signals)
