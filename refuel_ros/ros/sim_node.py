"""sim_node: the docked-stack Simulator as a ROS 2 node (DESIGN.md §3).

Run:  ros2 run refuel_ros sim_node [--ros-args -p scenario:=trmm_100 -p real_time_factor:=0]

The node is a thin adapter: it owns a Simulator, steps it at ``rate_hz`` and publishes every
output with header stamps in sim time (the value on /clock). It paces itself on the steady clock,
never on sim time, so it must not be given use_sim_time. The integration loop runs in the main
thread and spins the executor between steps (ROS2.md §2.4): this keeps a lockstep wait from
blocking the subscription that ends it.
"""
import collections
import copy
import math
import os
import random
import time

from rclpy.clock import Clock, ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy._rclpy_pybind11 import RCLError

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Vector3Stamped
from sensor_msgs.msg import JointState
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult)
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from ..commands import Commands, REJECTIONS
from ..control.effort import Effort
from ..simulation import Simulator
from ..actuators.wheels import step_problem as wheel_step_problem
from ..dynamics.stack import slosh_step_problem
from ..errors import LogWriteError, RefuelError, fold
from ..messages import (
    CLOCK, CONTROL_TORQUE, FLOW_RATE_CMD, THRUSTER_CMD, TYPES, WHEEL_CMD, MessageBuilder,
    output_topics, sensor_topics, stamp_ns)
from ..markers import MARKERS, MarkerBuilder
from ..scenario import DEFAULT_SCENARIO, load_scenario
from ..sensors.suite import SensorSuite
from .lifetime import CallbackGuard, declare, run_node, say
from .recording import NodeRecording
from .types import RclpyTypes
from .warnings import Recent, Throttle

LOCKSTEP_REPUBLISH_S = 1.0  # wall seconds between re-publications while no controller answers
ACK_WAIT_S = 2.0  # wall seconds at exit for reliable subscribers to take the last steps
SPIN_PERIOD_S = 0.005  # running flat out, serve callbacks at least this often (wall seconds)
WHEEL_WARN_FRACTION = 0.9  # of max_speed: /diagnostics warns of a wheel near saturation
INPUTS = (CONTROL_TORQUE, FLOW_RATE_CMD, WHEEL_CMD, THRUSTER_CMD)


def _float_range(low, high, description, read_only=False):
    return ParameterDescriptor(description=description, read_only=read_only,
                               floating_point_range=[FloatingPointRange(
                                   from_value=low, to_value=high, step=0.0)])


LIVE_LIMITS = ('max_control_torque',)  # read-only after start unless allow_live_limits
DESCRIPTION_CHARS = 160  # a scenario description is cut to this in the start-up line

PARAMETERS = {
    # name: (default, descriptor); allow_live_limits first: the limits' descriptors need it
    'allow_live_limits': (False, ParameterDescriptor(
        description='let max_control_torque be changed after start (by anyone on the domain)',
        read_only=True)),
    'name_check_s': (5.0, _float_range(0.0, 3600.0, 'wall seconds after start in which '
                                       'finding another node of this name stops this one',
                                       read_only=True)),
    'scenario': (DEFAULT_SCENARIO, ParameterDescriptor(
        description='built-in scenario name or path to a scenario .yaml', read_only=True)),
    'rate_hz': (100.0, _float_range(0.1, 10000.0, 'integration and output steps per sim '
                                    'second', read_only=True)),
    'real_time_factor': (1.0, _float_range(0.0, 1000.0, 'sim seconds per wall second; '
                                           '0 runs as fast as possible')),
    'lockstep': (False, ParameterDescriptor(
        description='wait for a command (control_torque, wheel_cmd or thruster_cmd) stamped '
        'with each step before the next',
        read_only=True)),
    'lockstep_timeout_s': (1.0, _float_range(0.001, 60.0, 'wall seconds to wait for the '
                                             'controller in lockstep before holding')),
    'publish_clock': (True, ParameterDescriptor(description='publish /clock every step')),
    'control_timeout_s': (1.0, _float_range(0.0, 3600.0, 'sim seconds after which a control '
                                            'torque or wheel command is dropped to zero '
                                            '(0: never)')),
    'max_control_torque': (10.0, _float_range(0.0, 1.0e6, 'control torque norm limit, N·m')),
    'start_paused': (False, ParameterDescriptor(
        description='hold at step 0 until refuel/pause is called with data: false (to set up '
        'recorders and viewers first)', read_only=True)),
    'duration_s': (0.0, _float_range(0.0, 1.0e9, 'sim seconds to run, 0 = until stopped',
                                     read_only=True)),
    'record': ('', ParameterDescriptor(description='log directory to write (rosbag2 MCAP) '
                                       'with every output and input; empty: none',
                                       read_only=True)),
    'state_reliability': ('reliable', ParameterDescriptor(
        description='QoS reliability of the state topics: reliable or best_effort',
        read_only=True)),
    'state_depth': (1000, ParameterDescriptor(
        description='history depth of the state topics: how many steps a slow reliable '
        'subscriber (a recorder) may fall behind before it loses any', read_only=True,
        integer_range=[IntegerRange(from_value=1, to_value=100000, step=1)])),
    'status_period_s': (5.0, _float_range(0.0, 3600.0, 'wall seconds between status log '
                                          'lines (0: none)', read_only=True)),
    'markers_hz': (10.0, _float_range(0.0, 100.0, 'refuel/markers (the stack drawn for RViz '
                                      'and Foxglove) per wall second, at most; 0: none')),
}

TOPICS = (  # (name, type, out/in, content) for --help; relative names move with __ns
    ('refuel/attitude', 'geometry_msgs/QuaternionStamped', 'out', 'q of stack w.r.t. eci'),
    ('refuel/angular_velocity', 'geometry_msgs/Vector3Stamped', 'out', 'rad/s, stack axes'),
    ('refuel/euler_321', 'geometry_msgs/Vector3Stamped', 'out',
     'roll, pitch, yaw w.r.t. frame_id (lvlh or eci)'),
    ('refuel/mass_properties', 'geometry_msgs/InertiaStamped', 'out',
     'mass, COM (stack), inertia about the COM'),
    ('refuel/transfer', 'std_msgs/Float64MultiArray', 'out',
     'donor, receiver fuel (kg), flow (kg/s), moved (kg)'),
    ('refuel/torque/<source>', 'geometry_msgs/WrenchStamped', 'out',
     'about the COM, stack axes (mass_flow, control, environment, total)'),
    ('refuel/odometry', 'nav_msgs/Odometry', 'out', 'COM position in eci, attitude, twist'),
    ('refuel/angular_momentum', 'geometry_msgs/Vector3Stamped', 'out',
     'the whole system\'s H about its COM, N m s, eci (rigid + line, slosh, wheels, feed lines)'),
    ('refuel/energy', 'std_msgs/Float64MultiArray', 'out',
     'kinetic, rotational, slosh potential energy (J)'),
    ('refuel/slosh', 'std_msgs/Float64MultiArray', 'out',
     'slosh displacement (m) and rate (m/s) per tank and axis (with slosh)'),
    ('refuel/wheels', 'sensor_msgs/JointState', 'out',
     'wheel speed rel. body (rad/s) as velocity, motor torque (N m) as effort (with wheels)'),
    ('refuel/imu', 'sensor_msgs/Imu', 'out',
     'gyro (rad/s) and specific force (m/s^2) with noise, stack; no orientation (with an IMU)'),
    ('refuel/star_tracker', 'sensor_msgs/Imu', 'out',
     'measured q of stack w.r.t. eci with covariance; none in a Sun outage (with a tracker)'),
    ('refuel/markers', 'visualization_msgs/MarkerArray', 'out',
     'the stack drawn in eci axes about the COM, <= markers_hz'),
    ('/clock', 'rosgraph_msgs/Clock', 'out', 'sim time, every step (publish_clock)'),
    ('/diagnostics', 'diagnostic_msgs/DiagnosticArray', 'out', '1 Hz status'),
    ('refuel/control_torque', 'geometry_msgs/Vector3Stamped', 'in',
     'N m about the COM, frame_id stack or stack_com'),
    ('refuel/flow_rate_cmd', 'std_msgs/Float64', 'in', 'kg/s from donor to receiver'),
    ('refuel/wheel_cmd', 'sensor_msgs/JointState', 'in',
     'effort = motor torque (N m) per named wheel, stamped like control_torque'),
    ('refuel/thruster_cmd', 'sensor_msgs/JointState', 'in',
     'effort = on-time (s) in the coming step per named thruster, stamped'))
SERVICES = (
    ('refuel/reset', 'std_srvs/Trigger', 'back to the scenario\'s initial state'),
    ('refuel/pause', 'std_srvs/SetBool', 'data: true pauses, false runs'),
    ('refuel/step', 'std_srvs/Trigger', 'one step while paused'))


class SimNode(Node):
    """Publishes the docked stack's state each step; takes flow and torque commands."""

    def __init__(self, **kwargs):
        super().__init__('sim_node', **kwargs)
        self.guard = CallbackGuard(self)
        self._warn = Throttle(self.get_logger())
        self.recent = Recent()
        for name, (default, descriptor) in PARAMETERS.items():
            if name in LIVE_LIMITS:
                descriptor = copy.deepcopy(descriptor)
                descriptor.read_only = not self.get_parameter('allow_live_limits').value
            declare(self, name, default, descriptor)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        p = {name: self.get_parameter(name).value for name in PARAMETERS}
        if self.get_parameter('use_sim_time').value:
            raise RefuelError('sim_node produces sim time; do not set use_sim_time on it')
        if p['state_reliability'] not in ('reliable', 'best_effort'):
            raise RefuelError('state_reliability must be reliable or best_effort')
        self.scenario = load_scenario(p['scenario'])
        self.status_name = f'refuel_ros: {self.get_fully_qualified_name()}'
        self.name_check = NameCheck(self, p['name_check_s'])
        self.sim = Simulator(self.scenario)
        self.dt = 1.0 / p['rate_hz']
        for problem in (slosh_step_problem(self.scenario, self.dt),
                        wheel_step_problem(self.scenario.wheels, self.dt)):
            if problem:
                self.get_logger().warning(f'{problem} (raise rate_hz)')
        self.sensors = SensorSuite(self.scenario.sensors)
        self.effort = Effort()  # what the control cost, whoever commands (control/effort.py)
        self._sensor_out = []  # this step's sensor messages (republished with its state)
        for name, spec in (('imu', self.scenario.sensors.imu),
                           ('star_tracker', self.scenario.sensors.star_tracker)):
            if spec is not None and spec.rate_hz > p['rate_hz'] * (1.0 + 1e-9):
                self.get_logger().warning(
                    f'sensors.{name}.rate_hz {spec.rate_hz:g} is above rate_hz '
                    f'{p["rate_hz"]:g}: it reads once per step (its noise per reading stays '
                    'that of its own rate)')
        self.rtf = p['real_time_factor']
        self.lockstep = p['lockstep']
        self.lockstep_timeout = p['lockstep_timeout_s']
        self.publish_clock = p['publish_clock']
        self.duration = p['duration_s']
        self.commands = Commands(self.sim, p['max_control_torque'], p['control_timeout_s'],
                                 self.lockstep, step_s=self.dt)
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)

        first = self.sim.sample()
        self.torque_sources = tuple(first.torques)
        self._last_spin = 0.0
        tr = self.scenario.transfer
        self.types = RclpyTypes()
        self.slosh_labels = first.slosh_labels
        self.builder = MessageBuilder(self.types, self.scenario.tank_index(tr.source),
                                      self.scenario.tank_index(tr.target), self.torque_sources,
                                      self.slosh_labels, self.sim.wheel_names)
        self.picture = MarkerBuilder(self.types, self.scenario)
        self.markers_hz = p['markers_hz']
        self._markers_due = -math.inf  # monotonic time from which the next markers may go out
        self.markers_sent = collections.deque(maxlen=1000)  # when they went out (monotonic)
        self._create_interfaces(p)
        self.recording = None
        self.recording_error = None
        if p['record']:
            self.recording = NodeRecording(
                p['record'], self.scenario, rate_hz=p['rate_hz'], lockstep=self.lockstep,
                max_control_torque=p['max_control_torque'],
                control_timeout_s=p['control_timeout_s'])
            self._register_recording()

        self._reset_run_state()
        self._ticked = False
        self.paused = p['start_paused']
        self._publish(first)
        self._publish_diagnostics()  # at once: a twin learns our age without waiting 1 s
        description = fold(self.scenario.description, DESCRIPTION_CHARS)
        self.get_logger().info(
            f'scenario {self.scenario.name}: {description}; '
            f'{p["rate_hz"]:g} Hz, real_time_factor {self.rtf:g}'
            + (', lockstep' if self.lockstep else '')
            + (', paused until refuel/pause {data: false}' if self.paused else '')
            + (f', recording to {p["record"]}' if self.recording else ''))

    # ----------------------------------------------------------------------------- interfaces

    def _create_interfaces(self, p):
        reliability = (ReliabilityPolicy.RELIABLE if p['state_reliability'] == 'reliable'
                       else ReliabilityPolicy.BEST_EFFORT)
        # Deep: a reliable reader that stalls (a recorder on a loaded machine) is re-sent what
        # it missed from this history; at depth 10 a 30 ms stall at 1 200 steps/s lost steps.
        # Transient local: a recorder that matches after discovery (0.3-2.7 s here) is sent
        # the history first, so it has the run from step 0. /clock alike: a best-effort,
        # volatile clock subscriber (rclpy's) matches and is unaffected.
        state_qos = QoSProfile(depth=p['state_depth'], reliability=reliability,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.state_qos = state_qos
        self.pubs = {}
        for topic, msgtype in self._output_topics().items():
            if topic != CLOCK:
                self.pubs[topic] = self.create_publisher(self.types[msgtype], topic, state_qos)
        self.clock_topic = self.resolve_topic_name(CLOCK)  # after remaps (/clock:=...)
        self._clock_publisher(p['publish_clock'])
        self.markers_pub = self.create_publisher(self.types['visualization_msgs/msg/MarkerArray'],
                                                 MARKERS, state_qos)
        self.diagnostics_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.input_events = {'incompatible_qos': 0, 'messages_lost': 0}
        self.publish_refused = 0  # samples the middleware would not take (see _send)
        events = SubscriptionEventCallbacks(
            incompatible_qos=self.guard(self._on_incompatible_qos),
            message_lost=self.guard(self._on_message_lost))
        self.inputs = {
            CONTROL_TORQUE: self.create_subscription(
                Vector3Stamped, CONTROL_TORQUE, self.guard(self._on_control_torque), 10,
                event_callbacks=events),
            FLOW_RATE_CMD: self.create_subscription(
                Float64, FLOW_RATE_CMD, self.guard(self._on_flow_rate), 10,
                event_callbacks=events),
            WHEEL_CMD: self.create_subscription(
                JointState, WHEEL_CMD, self.guard(self._on_wheel_cmd), 10,
                event_callbacks=events),
            THRUSTER_CMD: self.create_subscription(
                JointState, THRUSTER_CMD, self.guard(self._on_thruster_cmd), 10,
                event_callbacks=events)}
        self.create_service(Trigger, 'refuel/reset', self.guard(self._on_reset))
        self.create_service(SetBool, 'refuel/pause', self.guard(self._on_pause))
        self.create_service(Trigger, 'refuel/step', self.guard(self._on_step))
        self.create_timer(1.0, self.guard(self._publish_diagnostics), clock=self.steady)
        if p['status_period_s'] > 0.0:
            self.create_timer(p['status_period_s'], self.guard(self._log_status),
                              clock=self.steady)

    def _output_topics(self):
        topics = output_topics(self.torque_sources, bool(self.slosh_labels),
                               bool(self.sim.wheel_names))
        topics.update(sensor_topics(self.scenario.sensors))
        return topics

    def _clock_publisher(self, on):
        """/clock exists only while publish_clock is true: a silent publisher would still
        count as a second clock in another stack's graph."""
        if on and CLOCK not in self.pubs:
            self.pubs[CLOCK] = self.create_publisher(self.types[TYPES[CLOCK]], CLOCK,
                                                     self.state_qos)
        elif not on and CLOCK in self.pubs:
            self.destroy_publisher(self.pubs.pop(CLOCK))

    def _register_recording(self):
        for topic, msgtype in self._output_topics().items():
            name = self.clock_topic if topic == CLOCK else self.pubs[topic].topic_name
            self.recording.add_topic(name, msgtype, self.state_qos, fixed=True)
        self.recording.add_topic(self.markers_pub.topic_name,
                                 'visualization_msgs/msg/MarkerArray',
                                 self.markers_pub.qos_profile, fixed=True)
        self.recording.add_topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                                 self.diagnostics_pub.qos_profile)
        for topic in INPUTS:
            self.recording.add_topic(self._resolve(topic), TYPES[topic],
                                     self.inputs[topic].qos_profile)

    def _resolve(self, topic):
        return self.resolve_topic_name(topic)

    def _on_set_parameters(self, params):
        for param in params:
            if param.name == 'use_sim_time' and param.value:
                return SetParametersResult(
                    successful=False, reason='sim_node produces sim time (/clock); it paces '
                    'itself on the steady clock and cannot use it')
        for param in params:
            if param.name == 'real_time_factor':
                self.rtf = param.value
                self._schedule_from_now()
            elif param.name == 'lockstep_timeout_s':
                self.lockstep_timeout = param.value
            elif param.name == 'publish_clock':
                self.publish_clock = param.value
                self._clock_publisher(param.value)
            elif param.name == 'control_timeout_s':
                self.commands.control_timeout = param.value
            elif param.name == 'max_control_torque':
                self.commands.max_torque = param.value
            elif param.name == 'markers_hz':
                self.markers_hz = param.value
        return SetParametersResult(successful=True)

    # ----------------------------------------------------------------------------- callbacks

    def _on_control_torque(self, msg):
        self._record_input(CONTROL_TORQUE, msg)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self._warn(self.commands.torque(msg.header.frame_id,
                                        (msg.vector.x, msg.vector.y, msg.vector.z), stamp))

    def _on_wheel_cmd(self, msg):
        self._record_input(WHEEL_CMD, msg)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self._warn(self.commands.wheel_torques(msg.name, msg.effort, stamp))

    def _on_thruster_cmd(self, msg):
        self._record_input(THRUSTER_CMD, msg)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self._warn(self.commands.thrusters(msg.name, msg.effort, stamp))

    def _on_flow_rate(self, msg):
        self._record_input(FLOW_RATE_CMD, msg)
        self._warn(self.commands.flow(msg.data))

    def _on_incompatible_qos(self, info):
        self.input_events['incompatible_qos'] += 1
        self._warn(('incompatible_qos', 'a publisher to one of our inputs offers QoS we cannot '
                    'match (e.g. best_effort against our reliable subscription): it is not '
                    'heard. Publish reliable.'))

    def _on_message_lost(self, info):
        self.input_events['messages_lost'] += info.total_count_change

    def _unheard_publishers(self):
        """Publishers to our inputs that offer best effort: now, not ever (the QoS event
        fires once per match attempt)."""
        return sum(1 for topic in INPUTS
                   for info in self.get_publishers_info_by_topic(self._resolve(topic))
                   if info.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT)

    def _on_reset(self, request, response):
        t_before = self.sim.t
        if self.recording is not None:
            try:
                self.recording.note_reset(stamp_ns(self.sim.t))
            except LogWriteError as exc:
                self._record_failed(exc)
        self.sim.reset()
        self.sensors.reset()
        self.effort.reset()
        self._reset_run_state(keep_controller=True)
        self._publish(self.sim.sample())
        self.get_logger().info(f'reset at t = {t_before:.3f} s to the scenario\'s initial '
                               'state (refuel/reset)')
        response.success, response.message = True, 'reset to the scenario\'s initial state'
        return response

    def _on_pause(self, request, response):
        was = self.paused
        self.paused = bool(request.data)
        if not self.paused:
            self._schedule_from_now()
        state = 'paused' if self.paused else 'running'
        self.get_logger().info(f'{state} at t = {self.sim.t:.3f} s (refuel/pause'
                               + (', no change)' if was == self.paused else ')'))
        response.success = True
        response.message = state
        return response

    def _on_step(self, request, response):
        if not self.paused:
            response.success = False
            response.message = 'not paused: call refuel/pause with data: true first'
            return response
        self._advance()
        self.get_logger().info(f'stepped to t = {self.sim.t:.6f} s (refuel/step)')
        response.success, response.message = True, f't = {self.sim.t:.6f} s'
        return response

    def _record_input(self, topic, msg):
        self._record(self._resolve(topic), stamp_ns(self.sim.t), msg)

    def _record(self, name, t_ns, msg):
        """Write to the recording and return the CDR bytes written (None when not recording);
        a write error (disk full) ends the recording, not the run."""
        if self.recording is None:
            return None
        try:
            return self.recording.write(name, t_ns, msg)
        except LogWriteError as exc:
            self._record_failed(exc)
            return None

    def _record_failed(self, exc):
        self.recording_error = str(exc)
        self.recording = None
        self.exit_code = 1  # the run goes on, but a script must learn the log is short
        self.get_logger().error(f'recording stopped, simulation goes on: {exc}')

    # ----------------------------------------------------------------------------- the step

    def _reset_run_state(self, keep_controller=False):
        self.steps = 0
        self.late_steps = 0
        self.paused = False
        self.done = False
        self.commands.reset(keep_controller)
        self.commands.awaiting = stamp_ns(self.sim.t) if self.lockstep else None
        self.await_started = time.monotonic()
        self.last_republish = time.monotonic()
        self.lockstep_timeouts = 0
        self._rtf_window = (time.monotonic(), self.sim.t)
        self.achieved_rtf = 0.0
        self._schedule_from_now()

    def _schedule_from_now(self):
        self.schedule_origin = (time.monotonic(), self.steps)

    def _next_due(self):
        """Wall (monotonic) time at which the next step is due under real_time_factor."""
        wall0, step0 = self.schedule_origin
        return wall0 + (self.steps + 1 - step0) * self.dt / self.rtf

    def tick(self):
        """Do what is due now (at most one step); return seconds until something is next due."""
        now = time.monotonic()
        self.name_check.poll(now)
        if not self._ticked:  # the schedule starts with the loop, not with __init__ (which
            self._ticked = True  # publishes step 0 and its markers first): no late first steps
            self._schedule_from_now()
        if self.done or self.paused:
            return 0.1
        if self.commands.awaiting is not None:
            wait = self._lockstep_wait(now)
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
                self._schedule_from_now()
        self._advance()
        return 0.0

    def _lockstep_wait(self, now):
        """None when the step may go ahead, else seconds to wait (republishing if needed)."""
        if not self.commands.answered:
            if now - self.last_republish >= LOCKSTEP_REPUBLISH_S:
                self.last_republish = now
                self._publish(self.sim.sample(), fresh=False)
            return LOCKSTEP_REPUBLISH_S - (now - self.last_republish)
        remaining = self.lockstep_timeout - (now - self.await_started)
        if remaining > 0.0:
            return remaining
        self.lockstep_timeouts += 1
        if self.commands.controller != 'stale':  # one line per outage, not per step
            self.get_logger().warning(
                f'lockstep: no command for t = {self.sim.t:.6f} s within '
                f'{self.lockstep_timeout:g} s; holding the last command and going on '
                '(controller: stale until it answers again; counted on /diagnostics)')
        self.commands.timed_out()
        return None

    def _advance(self):
        """One integration step, then publish its outputs."""
        self._warn(self.commands.before_step())
        self.effort.add_step(self.sim, self.dt)
        self.sim.step(self.dt)
        self.steps += 1
        if self.sim.events and self.sim.events[-1][0] > self.sim.t - self.dt:
            t_event, reason = self.sim.events[-1]
            self.get_logger().info(f'flow stopped at t = {t_event:.3f} s: {reason}')
        self._publish(self.sim.sample())
        if self.lockstep:
            self.commands.awaiting = stamp_ns(self.sim.t)
            self.await_started = time.monotonic()
        if self._at_end():
            self.done = True
            self.get_logger().info(f'duration {self.duration:g} s reached')

    def _at_end(self):
        return self.duration > 0.0 and self.sim.t >= self.duration - 1e-9

    def _momentum_values(self):
        """|H| of the whole system and the internal parts (line, slosh) for /diagnostics."""
        sample = self.sim.sample()
        out = {'angular_momentum_nms': f'{math.hypot(*sample.angular_momentum):.9g}'}
        if self.sim.line is not None:
            out['line_momentum_nms'] = f'{math.hypot(*sample.line_momentum):.6g}'
        if self.sim.slosh is not None:
            n = self.sim.slosh.n
            out['slosh_peak_displacement_m'] = f'{max(map(abs, sample.slosh[:n])):.6g}'
        if self.sensors.tracker is not None:
            out['star_tracker_outages'] = self.sensors.outages
        out.update({f'effort_{k}': f'{v:.9g}' for k, v in
                    self.effort.values(wheels=self.sim.wheels is not None,
                                       thrusters=self.sim.rcs is not None).items()})
        for name, speed, torque in zip(self.sim.wheel_names, sample.wheel_speed,
                                       sample.wheel_torque):
            out[f'wheel_{name}_speed_rad_s'] = f'{speed:.9g}'
            out[f'wheel_{name}_torque_nm'] = f'{torque:.9g}'
        return out

    def _saturating_wheels(self):
        """Wheels beyond WHEEL_WARN_FRACTION of their max_speed."""
        return [w.name for w, speed in zip(self.scenario.wheels, self.sim.wheel_speeds)
                if abs(speed) > WHEEL_WARN_FRACTION * w.max_speed]

    def _publish(self, sample, fresh=True):
        """Publish one step's outputs; record them all first, so that a signal landing
        mid-publish (rcl then raises) never leaves a step half-recorded. When recording, the
        recorded bytes are what is published (serialized once, not twice). fresh: a new step,
        whose sensors are read (else the step's readings are sent again)."""
        out = [(CLOCK, self.builder.clock(sample.t))] if self.publish_clock else []
        out += self.builder.messages(sample)
        if fresh:
            readings = self.sensors.read(sample.t, stamp_ns(sample.t),
                                         lambda: self._truth(sample))
            self._sensor_out = self.builder.sensor_messages(readings, self.sensors)
        out += self._sensor_out
        if self.recording is not None:
            ns = stamp_ns(sample.t)
            out = [(topic, self._record(self.pubs[topic].topic_name, ns, msg) or msg)
                   for topic, msg in out]
        for topic, msg in out:
            self._send(self.pubs[topic], msg)
        self._publish_markers(sample)

    def _truth(self, sample):
        return self.sim.sensor_truth(self.sensors.imu_position, sample)

    def _send(self, publisher, msg):
        """publish(). A reliable reader that stops taking data (a frozen or dead recorder)
        fills the writer's history, and Fast DDS then refuses the sample after its blocking
        time (rmw 'cannot publish data'): counted on /diagnostics and warned, the run goes on.
        A refusal while rclpy shuts down (a signal) still ends the loop."""
        try:
            publisher.publish(msg)
        except RCLError as exc:
            if not self.context.ok():
                raise
            self.publish_refused += 1
            self._warn(('publish_refused', f'{publisher.topic_name}: the middleware refused a '
                        f'sample ({fold(exc, 120)}); a reliable subscriber has stopped taking '
                        'data. Counted as publish_refused on /diagnostics; the run goes on.'))

    def _publish_markers(self, sample):
        """refuel/markers at most markers_hz per wall second (drawing costs ~1 ms, far more
        than a step), always for step 0."""
        now = time.monotonic()
        if self.markers_hz <= 0.0 or (now < self._markers_due and self.steps > 0
                                      and not self._at_end()):
            return
        # the next slot one period after the one that was due, so the rate holds at
        # markers_hz with discrete steps; after a pause (behind by more), a period from now
        period = 1.0 / self.markers_hz
        due = self._markers_due + period
        self._markers_due = due if due > now - period else now + period
        self.markers_sent.append(now)
        msg = self.picture.markers(sample)
        self._send(self.markers_pub, self._record(self.markers_pub.topic_name,
                                                  stamp_ns(sample.t), msg) or msg)

    # ----------------------------------------------------------------------------- reporting

    def _measure_rtf(self):
        wall0, sim0 = self._rtf_window
        now = time.monotonic()
        if now - wall0 > 0.0:
            self.achieved_rtf = (self.sim.t - sim0) / (now - wall0)
        self._rtf_window = (now, self.sim.t)

    def _publish_diagnostics(self):
        self._measure_rtf()
        stop = self.sim.flow_stop_reason
        # counted events warn while they keep happening (Recent), states while they hold
        recent = self.recent.update({
            'lockstep timeouts': self.lockstep_timeouts, 'late steps': self.late_steps,
            'rejected inputs': sum(self.commands.rejected.values()),
            'callback errors': self.guard.count})
        unheard = self._unheard_publishers()
        clock_topic = self.clock_topic
        clocks = len(self.get_publishers_info_by_topic(clock_topic))
        saturating = self._saturating_wheels()
        warn = [w for w, on in (
            ('controller stale', self.commands.controller == 'stale'),
            ('lockstep timeouts', 'lockstep timeouts' in recent),
            ('rejected inputs', 'rejected inputs' in recent),
            (f'flow stopped: {stop}', stop is not None),
            ('late steps', 'late steps' in recent),
            (f'{unheard} input publisher(s) with incompatible QoS', unheard),
            ('callback errors', 'callback errors' in recent),
            (f'{clocks} publishers on {clock_topic}: time bases interleave (publish_clock:=false '
             'on all stacks but one, or remap /clock)', self.publish_clock and clocks > 1),
            ('recording stopped', self.recording_error is not None),
            (f'wheels near saturation: {", ".join(saturating)}', saturating)) if on]
        twins = self.name_check.twins()
        error = [f'{twins} nodes named {self.get_fully_qualified_name()} on this domain']\
            if twins > 1 else []
        if error and not self.name_check.warned:
            self.name_check.warned = True
            self.get_logger().error(f'{error[0]}: their outputs interleave; the newer one '
                                    'should stop (rename or namespace it)')
        level = DiagnosticStatus.ERROR if error else (
            DiagnosticStatus.WARN if warn else DiagnosticStatus.OK)
        status = DiagnosticStatus(
            level=level,
            name=self.status_name, hardware_id=self.scenario.name,
            message=', '.join(error + warn) if error or warn else 'running')
        fuel = self.sim.fuel
        values = {
            'started_at_ns': self.name_check.started[0], 'instance': self.name_check.instance,
            'sim_time_s': f'{self.sim.t:.6f}', 'steps': self.steps,
            'real_time_factor_target': self.rtf, 'real_time_factor_achieved':
                f'{self.achieved_rtf:.3f}', 'late_steps': self.late_steps,
            'paused': self.paused, 'lockstep': self.lockstep,
            'lockstep_timeouts': self.lockstep_timeouts, 'controller': self.commands.controller,
            'flow_command_kg_s': self.sim.flow_command, 'flow_rate_kg_s': self.sim.flow_rate,
            'flow_stop_reason': stop or '', 'transferred_kg': f'{self.sim.transferred:.6f}',
            'clock_topic': clock_topic, 'clock_publishers': clocks,
        }
        values.update({f'fuel_{n}_kg': f'{f:.6f}' for n, f in zip(self.sim.tank_names, fuel)})
        values.update(self._momentum_values())
        for reason in REJECTIONS:
            values[f'rejected_{reason}'] = self.commands.rejected[reason]
        values.update(self.commands.adjusted)
        values.update({f'received_{k}': self.commands.received[k]
                       for k in ('torque', 'flow', 'wheels', 'thrusters')})
        values.update(self.input_events)
        values['publish_refused'] = self.publish_refused
        values['callback_errors'] = self.guard.count
        values['last_callback_error'] = self.guard.last
        values['recording_error'] = self.recording_error or ''
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        self.last_status = status  # what the node last said (tests read it, not the wire)
        msg = DiagnosticArray(status=[status])
        ns = stamp_ns(self.sim.t)
        msg.header.stamp = Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        self._send(self.diagnostics_pub, self._record('/diagnostics', ns, msg) or msg)
        if self.recording is not None:  # at most 1 s of the recording is lost to a SIGKILL
            try:
                self.recording.flush()
            except LogWriteError as exc:
                self._record_failed(exc)

    def _log_status(self):
        omega = self.sim.omega
        self.get_logger().info(
            f't = {self.sim.t:9.2f} s  rtf {self.achieved_rtf:6.2f}  moved '
            f'{self.sim.transferred:9.3f} kg  flow {self.sim.flow_rate:.4g} kg/s  '
            f'|w| {math.sqrt(float(omega @ omega)):.6f} rad/s'
            + ('  [paused]' if self.paused else '')
            + ('  [waiting for controller]' if self.commands.awaiting is not None
               and not self.commands.answered else ''))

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
        self._wait_for_acks()
        if self.recording is not None:
            recording, self.recording = self.recording, None
            say(self, f'finalising the recording ({recording.count} messages)')
            try:
                recording.close()
                say(self, f'recording finalised ({recording.count} messages)')
            except LogWriteError as exc:  # a full disk at the last moment: exit 1, as mid-run
                say(self, f'recording could not be finalised: {exc}', level='error')
                self.exit_code = 1

    def _wait_for_acks(self):
        """A reliable reader still taking the last steps loses them if the writer goes now;
        wait for its acknowledgements, ACK_WAIT_S at most in all (a dead reader must not
        hold the exit)."""
        if not self.context.ok():
            return
        deadline = time.monotonic() + ACK_WAIT_S
        # every reliable publisher a recorder takes: the state topics, /clock, the markers
        # (they were left out, and a recorder lost the last markers uncounted), /diagnostics
        for pub in [*self.pubs.values(), self.markers_pub, self.diagnostics_pub]:
            left = deadline - time.monotonic()
            if left <= 0.0 or not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                say(self, 'exiting before every reliable subscriber acknowledged the last '
                    f'steps (waited {ACK_WAIT_S:g} s)')
                return


class NameCheck:
    """Two nodes of one name interleave their outputs and both obey one reset or
    SetParameters call; the newer one must go. DDS discovery of a running peer took 0.3 to
    2.7 s here, so for the first ``seconds`` after start the graph is polled. Age comes from
    /diagnostics, where every sim_node says when it started (``started_at_ns``, with an
    ``instance`` id to tell twins apart): seeing an older twin stops this node (RefuelError,
    exit 2); a twin whose age is not heard within UNKNOWN_S is taken as older. A twin that
    appears after the window is the other node's to refuse; until it does, /diagnostics
    reports ERROR."""

    PERIOD_S = 0.1  # a graph query costs tens of µs: negligible at this rate
    UNKNOWN_S = 10.0  # wall s a twin may stay without saying its age

    def __init__(self, node, seconds):
        self.node = node
        self.started = (time.time_ns(), f'{os.getpid()}-{random.getrandbits(32):08x}')
        self.until = time.monotonic() + seconds
        self.next = 0.0
        self.warned = False
        self.seen_at = None  # when a twin of unknown age was first seen
        self.ages = {}  # instance -> started_at_ns of same-named nodes heard on /diagnostics
        self.sub = None
        if seconds > 0.0:
            self.sub = node.create_subscription(DiagnosticArray, '/diagnostics',
                                                node.guard(self._on_diagnostics), 10)

    @property
    def instance(self):
        return self.started[1]

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name != self.node.status_name:
                continue
            values = {kv.key: kv.value for kv in status.values}
            if values.get('instance', self.instance) != self.instance:
                self.ages[values['instance']] = int(values.get('started_at_ns', '0'))

    def twins(self):
        """Nodes on the graph with this node's fully qualified name, itself included."""
        me = self.node.get_fully_qualified_name()
        return sum(1 for n in self.node.get_fully_qualified_node_names() if n == me)

    def poll(self, now):
        if now < self.next or (now >= self.until and self.seen_at is None):
            if now >= self.until and self.sub is not None:
                self.node.destroy_subscription(self.sub)
                self.sub = None
            return
        self.next = now + self.PERIOD_S
        if self.twins() < 2:
            self.seen_at = None
            return
        older = [i for i, t in self.ages.items() if (t, i) < self.started]
        self.seen_at = self.seen_at or now
        unheard = not self.ages and now - self.seen_at > self.UNKNOWN_S
        if older or unheard:  # a younger twin, heard, is its own to refuse
            raise RefuelError(
                f'another node named {self.node.get_fully_qualified_name()} is already running'
                ' on this ROS domain; give this one its own namespace (--ros-args -r '
                '__ns:=/stack2) or name (-r __node:=sim2)')


def _loop(node, stopping):
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not stopping() and not node.done:
        node.spin_once(executor)


def main(args=None, signals=None):
    return run_node('sim_node', SimNode, _loop, args, signals)
