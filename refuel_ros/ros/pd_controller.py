"""pd_controller: an example external attitude controller for sim_node.

Run:  ros2 run refuel_ros pd_controller --ros-args -p use_sim_time:=true

For every refuel/angular_velocity sample it answers on refuel/control_torque with the same
stamp (so it also drives a sim_node in lockstep), using the latest refuel/attitude:

    τ = −kp · 2 sign(q_e,w) q_e,xyz − kd · ω,     q_e = q_target* ⊗ q   (stack axes, N·m)

with q and q_target rotations of stack w.r.t. eci (scalar-first inside, x y z w on topics).
"""
import math

from rclpy.node import Node

from geometry_msgs.msg import QuaternionStamped, Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor

from ..messages import ANGULAR_VELOCITY, ATTITUDE, CONTROL_TORQUE
from ..dynamics.rotation import normalized
from ..errors import RefuelError
from .lifetime import CallbackGuard, declare, run_node, spin


def pd_torque(q, q_target, omega, kp, kd):
    """τ (N·m, stack axes) for attitude q and target q_target (w, x, y, z), rate omega (rad/s)."""
    tw, tx, ty, tz = q_target
    w, x, y, z = q
    # q_e = q_target* ⊗ q (Hamilton): the rotation still to undo, in stack axes
    ew = tw * w + tx * x + ty * y + tz * z
    ex = tw * x - tx * w - ty * z + tz * y
    ey = tw * y + tx * z - ty * w - tz * x
    ez = tw * z - tx * y + ty * x - tz * w
    sign = 1.0 if ew >= 0.0 else -1.0  # the shorter way round
    return tuple(-kp * 2.0 * sign * e - kd * wi for e, wi in zip((ex, ey, ez), omega))


def _gain(text):
    return ParameterDescriptor(description=text, floating_point_range=[
        FloatingPointRange(from_value=0.0, to_value=GAIN_MAX, step=0.0)])


GAIN_MAX = 1.0e9  # finite, non-negative gains: a negative kd pumps energy in
PARAMETERS = {
    'kp': (2.0, _gain('N·m per rad (changeable live)')),
    'kd': (200.0, _gain('N·m per rad/s (changeable live)')),
    'hold_initial': (True, ParameterDescriptor(
        description='hold the first attitude received (else target_xyzw)', read_only=True)),
    'target_xyzw': ([0.0, 0.0, 0.0, 1.0], ParameterDescriptor(
        description='target attitude of stack w.r.t. eci, x y z w', read_only=True)),
}
TOPICS = (
    ('refuel/attitude', 'geometry_msgs/QuaternionStamped', 'in', 'q of stack w.r.t. eci'),
    ('refuel/angular_velocity', 'geometry_msgs/Vector3Stamped', 'in',
     'each sample is answered, same stamp'),
    ('refuel/control_torque', 'geometry_msgs/Vector3Stamped', 'out',
     'N m about the COM, frame_id stack'))


class PdController(Node):
    """Rate damping plus attitude hold toward a fixed inertial attitude (by default the first
    one it sees)."""

    def __init__(self, **kwargs):
        super().__init__('pd_controller', **kwargs)
        for name, (default, descriptor) in PARAMETERS.items():
            declare(self, name, default, descriptor)
        self.target = None
        kp, kd = self.get_parameter('kp').value, self.get_parameter('kd').value
        self.get_logger().info(f'PD attitude control: kp {kp:g} N·m/rad, kd {kd:g} N·m·s/rad; '
                               'answering refuel/angular_velocity on refuel/control_torque')
        if not self.get_parameter('hold_initial').value:
            self.target = _unit_wxyz(self.get_parameter('target_xyzw').value)
            self._say_target('holding target_xyzw')
        self.attitude = None
        self.ignored = 0  # state messages with non-finite or zero values, not acted on
        guard = CallbackGuard(self)
        self.pub = self.create_publisher(Vector3Stamped, CONTROL_TORQUE, 10)
        self.create_subscription(QuaternionStamped, ATTITUDE, guard(self._on_attitude), 10)
        self.create_subscription(Vector3Stamped, ANGULAR_VELOCITY, guard(self._on_rate), 10)

    def _on_attitude(self, msg):
        q = msg.quaternion
        attitude = (q.w, q.x, q.y, q.z)
        unit = normalized(attitude) if all(math.isfinite(c) for c in attitude) else None
        if unit is None:
            self._ignore('attitude', attitude)
            return
        self.attitude = unit
        if self.target is None:
            self.target = self.attitude
            self._say_target('holding the first attitude received')

    def _say_target(self, why):
        w, x, y, z = self.target
        self.get_logger().info(f'{why}: q(stack w.r.t. eci) x y z w = {x:.6f} {y:.6f} '
                               f'{z:.6f} {w:.6f}')

    def _ignore(self, what, values):
        self.ignored += 1
        self.get_logger().warning(f'{what} {values} is not a usable state; ignored '
                                  f'({self.ignored} so far)', throttle_duration_sec=2.0)

    def _on_rate(self, msg):
        if self.attitude is None:
            return
        omega = (msg.vector.x, msg.vector.y, msg.vector.z)
        if not all(math.isfinite(c) for c in omega):
            self._ignore('angular velocity', omega)
            return
        torque = pd_torque(self.attitude, self.target, omega,
                           self.get_parameter('kp').value, self.get_parameter('kd').value)
        if not all(math.isfinite(c) for c in torque):  # e.g. kd × 1e308 rad/s
            self._ignore('angular velocity (its torque overflows)', omega)
            return
        out = Vector3Stamped()
        out.header.stamp = msg.header.stamp  # answers this step (lockstep)
        out.header.frame_id = 'stack'
        out.vector.x, out.vector.y, out.vector.z = torque
        self.pub.publish(out)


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
