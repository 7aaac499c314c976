"""pd_controller: the example external attitude controller for sim_node, a full GNC loop over
topics (control/gnc.py holds the loop itself, ROS-free).

Run:  ros2 run refuel_ros pd_controller --ros-args -p use_sim_time:=true
      ros2 run refuel_ros pd_controller --ros-args -p scenario:=oe_astro_nextsat_gnc \\
          -p actuator:=wheels -p feedback:=sensors

Each step of sim_node is answered once, with that step's stamp (so it also drives a sim_node in
lockstep), when every message of the step it needs has arrived (matched by header stamp, as
message_filters' exact-time policy does):

* feedback truth: refuel/attitude and refuel/angular_velocity;
* feedback sensors: refuel/imu and refuel/star_tracker when the scenario's schedule has them
  read at that stamp (sensors/suite.Schedule), refuel/angular_velocity only as the step's tick;
* actuator wheels: refuel/wheels as well (the wheel speeds, for momentum management).

The law is control/pd.py's: τ = −kp · 2 sign(q_e,w) q_e,xyz − kd · ω toward the first attitude
(or target_xyzw). actuator torque publishes τ on refuel/control_torque, wheels allocates it to
the scenario's wheels on refuel/wheel_cmd, thrusters to on-times of its RCS thrusters over the
coming step (``period_s``, sim_node's 1 / rate_hz) on refuel/thruster_cmd. The controller
needs the scenario sim_node runs (its wheels, thrusters and sensors): pass the same
``scenario``.
"""
import math

import numpy as np
from rclpy.node import Node

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rcl_interfaces.msg import SetParametersResult
from sensor_msgs.msg import Imu, JointState

from ..control.gnc import PD_DEFAULTS, Gnc
from ..control.pd import pd_torque  # noqa: F401 (the law, importable from here as before)
from ..dynamics.rotation import normalized
from ..errors import RefuelError
from ..messages import (
    ANGULAR_VELOCITY, ATTITUDE, CONTROL_TORQUE, IMU, STAR_TRACKER, THRUSTER_CMD, WHEEL_CMD,
    WHEELS)
from ..scenario import DEFAULT_SCENARIO, load_scenario
from ..sensors.suite import Schedule
from .lifetime import CallbackGuard, run_node, spin
from .parameters import declare_all, describe


def _gain(text):
    return describe(text, read_only=False, low=0.0, high=GAIN_MAX)


GAIN_MAX = 1.0e9  # finite, non-negative gains: a negative kd pumps energy in
PENDING_MAX = 1000  # steps kept while waiting for their messages (a free-running node)
PARAMETERS = {
    'kp': (PD_DEFAULTS['kp'], _gain('N·m per rad (changeable live)')),
    'kd': (PD_DEFAULTS['kd'], _gain('N·m per rad/s (changeable live)')),
    'k_null': (PD_DEFAULTS['k_null'], _gain('wheel null-space momentum gain, 1/s')),
    'hold_initial': (True, describe('hold the first attitude received (else target_xyzw)')),
    'target_xyzw': ([0.0, 0.0, 0.0, 1.0], describe('target attitude of stack w.r.t. eci, '
                                                   'x y z w')),
    'actuator': ('torque', describe('torque (refuel/control_torque), wheels (refuel/wheel_cmd)'
                                    ' or thrusters (refuel/thruster_cmd)')),
    'period_s': (0.01, describe("sim_node's step, 1 / rate_hz: the thrusters' pulse period",
                                low=1e-4, high=10.0)),
    'feedback': ('truth', describe('truth (refuel/attitude, angular_velocity) or sensors '
                                   '(refuel/imu, star_tracker through the MEKF)')),
    'scenario': (DEFAULT_SCENARIO, describe("sim_node's scenario (its wheels and sensors)")),
}
TOPICS = (
    ('refuel/attitude', 'geometry_msgs/QuaternionStamped', 'in', 'q of stack w.r.t. eci '
     '(feedback truth)'),
    ('refuel/angular_velocity', 'geometry_msgs/Vector3Stamped', 'in',
     'each step is answered once, same stamp'),
    ('refuel/imu', 'sensor_msgs/Imu', 'in', 'gyro (feedback sensors)'),
    ('refuel/star_tracker', 'sensor_msgs/Imu', 'in', 'attitude fixes (feedback sensors)'),
    ('refuel/wheels', 'sensor_msgs/JointState', 'in', 'wheel speeds (actuator wheels)'),
    ('refuel/control_torque', 'geometry_msgs/Vector3Stamped', 'out',
     'N m about the COM, frame_id stack (actuator torque)'),
    ('refuel/wheel_cmd', 'sensor_msgs/JointState', 'out',
     'motor torque per wheel, N m (actuator wheels)'),
    ('refuel/thruster_cmd', 'sensor_msgs/JointState', 'out',
     'on-time per thruster in the coming step, s (actuator thrusters)'))


def _stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


class PdController(Node):
    """The example GNC loop over topics: PD attitude hold with rate damping."""

    def __init__(self, **kwargs):
        super().__init__('pd_controller', **kwargs)
        p = declare_all(self, PARAMETERS)
        target = None if p['hold_initial'] else _unit_wxyz(p['target_xyzw'])
        scenario = load_scenario(p['scenario'])
        self._make_gnc = lambda: Gnc(scenario, p['actuator'], p['feedback'], p['kp'], p['kd'],
                                     p['k_null'], target, period=p['period_s'])
        self.gnc = self._make_gnc()
        self.last_answered = -1  # stamp (ns) of the step answered last
        self.schedule = Schedule(scenario.sensors)
        self.tracker_spec = scenario.sensors.star_tracker
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.pending = {}  # stamp (ns) -> {what: value} of the messages received for it
        self.answered = 0
        self.ignored = 0  # messages with non-finite or zero values, not acted on
        self.announced = target is not None
        self.get_logger().info(
            f'PD attitude control: kp {p["kp"]:g} N·m/rad, kd {p["kd"]:g} N·m·s/rad, '
            f'actuator {p["actuator"]}, feedback {p["feedback"]}, scenario {scenario.name}')
        if target is not None:
            self._say_target('holding target_xyzw', target)
        guard = CallbackGuard(self)
        self.pub = self.create_publisher(Vector3Stamped, CONTROL_TORQUE, 10)
        self.wheel_pub = self.create_publisher(JointState, WHEEL_CMD, 10)
        self.thruster_pub = self.create_publisher(JointState, THRUSTER_CMD, 10)
        self.create_subscription(Vector3Stamped, ANGULAR_VELOCITY, guard(self._on_rate), 10)
        if self.gnc.feedback == 'truth':
            self.create_subscription(QuaternionStamped, ATTITUDE, guard(self._on_attitude), 10)
        else:
            self.create_subscription(Imu, IMU, guard(self._on_imu), 10)
            self.create_subscription(Imu, STAR_TRACKER, guard(self._on_star_tracker), 10)
        if self.gnc.actuator == 'wheels':
            self.create_subscription(JointState, WHEELS, guard(self._on_wheels), 10)

    # ----------------------------------------------------------------------------- inputs

    def _on_set_parameters(self, params):
        for param in params:
            if param.name == 'kp':
                self.gnc.law.kp = float(param.value)
            elif param.name == 'kd':
                self.gnc.law.kd = float(param.value)
            elif param.name == 'k_null' and self.gnc.allocator is not None:
                self.gnc.allocator.k_null = float(param.value)
        return SetParametersResult(successful=True)

    def _on_attitude(self, msg):
        q = msg.quaternion
        attitude = (q.w, q.x, q.y, q.z)
        if not _usable_quaternion(attitude):
            return self._ignore('attitude', attitude)
        self._store(msg, 'attitude', attitude)  # as received: the law normalises it

    def _on_rate(self, msg):
        if _stamp(msg) < self.last_answered:  # the state's own topic, in order: a reset
            self._restart()
        omega = (msg.vector.x, msg.vector.y, msg.vector.z)
        if self.gnc.feedback == 'truth' and not all(math.isfinite(c) for c in omega):
            return self._ignore('angular velocity', omega)
        self._store(msg, 'rate', omega)

    def _on_wheels(self, msg):
        names = self.gnc.allocator.names
        speeds = dict(zip(msg.name, msg.velocity))
        if set(speeds) != set(names) or not all(math.isfinite(v) for v in speeds.values()):
            return self._ignore('wheel state', list(zip(msg.name, msg.velocity)))
        self._store(msg, 'wheels', tuple(speeds[n] for n in names))

    def _on_imu(self, msg):
        gyro = (msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z)
        if not all(math.isfinite(c) for c in gyro):
            return self._ignore('gyro', gyro)
        self._store(msg, 'imu', gyro)

    def _on_star_tracker(self, msg):
        if msg.orientation_covariance[0] == -1.0:  # an outage: the step's reading is none
            return self._store(msg, 'star_tracker', None)
        q = msg.orientation
        attitude = (q.w, q.x, q.y, q.z)
        covariance = np.array(msg.orientation_covariance, dtype=float).reshape(3, 3)
        if not _usable_quaternion(attitude) or not _covariance(covariance):
            return self._ignore('star tracker fix', attitude)
        self._store(msg, 'star_tracker', (attitude, covariance))

    def _restart(self):
        """sim_node went back in time (refuel/reset): start the loop again, as a new run."""
        kp, kd = self.gnc.law.kp, self.gnc.law.kd
        self.gnc = self._make_gnc()
        self.gnc.law.kp, self.gnc.law.kd = kp, kd  # as set live
        self.schedule.reset()
        self.pending.clear()
        self.last_answered = -1
        self.get_logger().info('the stamps went back (refuel/reset?): estimator and schedule '
                               'restarted')

    def _ignore(self, what, values):
        self.ignored += 1
        self.get_logger().warning(f'{what} {values} is not a usable measurement; ignored '
                                  f'({self.ignored} so far)', throttle_duration_sec=2.0)

    def _say_target(self, why, target):
        w, x, y, z = target
        self.get_logger().info(f'{why}: q(stack w.r.t. eci) x y z w = {x:.6f} {y:.6f} '
                               f'{z:.6f} {w:.6f}')

    # ----------------------------------------------------------------------------- the cycle

    def _store(self, msg, what, value):
        self.pending.setdefault(_stamp(msg), {})[what] = value
        while len(self.pending) > PENDING_MAX:
            self._skip(min(self.pending))
        self._answer_complete()

    def _needed(self, stamp):
        need = {'rate'}
        if self.gnc.feedback == 'truth':
            need.add('attitude')
        else:
            need.update(self.schedule.due(stamp))
        if self.gnc.actuator == 'wheels':
            need.add('wheels')
        return need

    def _answer_complete(self):
        """Answer, oldest first, every step whose messages are all in; steps older than an
        answered one are given up (a free-running node went on without them)."""
        complete = [s for s, got in self.pending.items() if self._needed(s) <= set(got)]
        if not complete:
            return
        newest = max(complete)
        for stamp in sorted(s for s in self.pending if s <= newest):
            got = self.pending.pop(stamp)
            if self._needed(stamp) <= set(got):
                self._cycle(stamp, got)
            else:
                self.schedule.take(stamp)

    def _skip(self, stamp):
        self.pending.pop(stamp)
        self.schedule.take(stamp)

    def _cycle(self, stamp, got):
        gnc = self.gnc
        self.schedule.take(stamp)
        self.last_answered = stamp
        t = stamp * 1e-9
        if 'attitude' in got:
            gnc.observe_truth(got['attitude'], got['rate'])
        if 'wheels' in got:
            gnc.observe_wheels(got['wheels'])
        if 'imu' in got:
            gnc.observe_imu(t, got['imu'])
        if got.get('star_tracker') is not None:
            q, covariance = got['star_tracker']
            try:
                gnc.observe_star_tracker(t, q, covariance)
            except np.linalg.LinAlgError:
                self._ignore('star tracker fix (singular update)', q)
        first = gnc.law.target is None
        command = gnc.command()  # idle (no torque) without an estimate: the step is answered
        if gnc.unusable:
            self._ignore('state (its torque overflows)', got.get('rate'))
        if first and not self.announced:
            self.announced = True
            self._say_target('holding the first attitude received', gnc.law.target)
        self._publish(stamp, command)

    def _publish(self, stamp, command):
        sec, nanosec = divmod(stamp, 1_000_000_000)
        if command.torque is not None:
            out = Vector3Stamped()
            out.header.stamp.sec, out.header.stamp.nanosec = sec, nanosec  # answers this step
            out.header.frame_id = 'stack'
            out.vector.x, out.vector.y, out.vector.z = command.torque
            self.pub.publish(out)
        for values, pub in ((command.wheels, self.wheel_pub),
                            (command.thrusters, self.thruster_pub)):
            if values is None:
                continue
            out = JointState(name=list(command.names), effort=list(values))
            out.header.stamp.sec, out.header.stamp.nanosec = sec, nanosec
            out.header.frame_id = 'stack'
            pub.publish(out)
        self.answered += 1


def _usable_quaternion(q):
    """Finite and not zero (the law and the filter normalise it, as offline)."""
    return all(math.isfinite(c) for c in q) and normalized(q) is not None


def _covariance(matrix):
    """Finite, symmetric and positive semi-definite (a noise-free axis has variance 0)."""
    if not np.all(np.isfinite(matrix)):
        return False
    if np.abs(matrix - matrix.T).max() > 1e-15 + 1e-9 * np.abs(matrix).max():
        return False
    values = np.linalg.eigvalsh(0.5 * (matrix + matrix.T))
    return bool(values[0] >= -1e-9 * max(values[-1], 0.0))


def _unit_wxyz(xyzw):
    """(w, x, y, z) of unit length from a target_xyzw parameter, or RefuelError."""
    if len(xyzw) != 4 or not all(math.isfinite(c) for c in xyzw):
        raise RefuelError(f'target_xyzw must be 4 finite numbers x, y, z, w; got {list(xyzw)}')
    x, y, z, w = xyzw
    unit = normalized((w, x, y, z))
    if unit is None:
        raise RefuelError('target_xyzw must not be the zero quaternion')
    return unit


def main(args=None, signals=None):
    return run_node('pd_controller', PdController, spin, args, signals)
