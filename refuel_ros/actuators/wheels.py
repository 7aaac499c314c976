"""Balanced reaction wheels as a state effector of the stack (dynamics/parts.py).

A gyrostat (Hughes, *Spacecraft Attitude Dynamics*, ch. 3.5; Basilisk's
reactionWheelStateEffector, balanced model): each rotor spins about a fixed axis e_i of the
structure with speed Ω_i relative to it. Its spin inertia J_i is part of its body's inertia (so
of I_C); what it adds beyond I_C ω is the relative spin,

    h = Σ J_i Ω_i e_i                                        (N·m·s, stack axes)

and each rotor has one row, its axial momentum balance,

    J_i (e_i · ω̇ + Ω̇_i) = u_i − f_i(Ω_i)

with u_i the motor torque on the rotor (its reaction −u_i e_i acts on the structure: an
internal torque, H is unchanged) and f_i the bearing friction. Eliminated onto the hub
(Basilisk's back-substitution): G B⁻¹ R = Σ J_i e_i e_iᵀ and G B⁻¹ f = Σ (u_i − f_i) e_i, so

    (I_C − Σ J_i e_i e_iᵀ) ω̇ = τ − İ_C ω − ω × H − Σ (u_i − f_i) e_i.

Limits (as a wheel drive applies them): the command is clamped to ±max_torque; a torque that
would spin the rotor further up tapers linearly to zero over the last TAPER of max_speed, so the
speed holds below max_speed without a discontinuity the integrator would chatter on. Friction
f = coulomb · tanh(Ω / FRICTION_SPEED) + viscous · Ω: Coulomb friction, smoothed within a
fraction of a revolution per minute of standstill.
"""
import math

from ..dynamics.parts import StatePart, Terms
from ..dynamics.vec import ZERO

TAPER = 0.01  # of max_speed: the band below it over which the accelerating torque fades out
FRICTION_SPEED = 0.01  # rad/s: Coulomb friction reaches tanh(1) = 76 % of its value here


FRICTION_TIME_MIN = 1e-3  # s: a rotor that friction stops faster is refused (no step resolves it)


def friction_time(wheel):
    """The shortest time constant (s) of a rotor's friction, J / (coulomb / FRICTION_SPEED +
    viscous): the fastest it damps its own speed (inf without friction)."""
    rate = wheel.coulomb / FRICTION_SPEED + wheel.viscous
    return wheel.inertia / rate if rate > 0.0 else float('inf')


def step_problem(wheels, dt):
    """A warning when a fixed step dt (s) is too long for a rotor's friction (RK4 is unstable
    beyond 2.8 time constants; 2 are asked for), or None."""
    short = [(w.name, friction_time(w)) for w in wheels if friction_time(w) < 2.0 * dt]
    if not short:
        return None
    name, tau = min(short, key=lambda item: item[1])
    return (f'wheel {name!r}: its friction time constant {tau:.3g} s is shorter than two steps '
            f'of {dt:g} s; the fixed step cannot follow it (shorten the step)')


def friction_torque(speed, coulomb, viscous):
    """Bearing friction (N·m) opposing a rotor's speed relative to the body (rad/s)."""
    return coulomb * math.tanh(speed / FRICTION_SPEED) + viscous * speed


def motor_torque(command, speed, max_torque, max_speed):
    """The torque (N·m) the drive applies for command (N·m) at speed (rad/s): clamped to
    ±max_torque, faded out near max_speed when it would spin the rotor further up."""
    u = max(-max_torque, min(max_torque, command))
    if u * speed > 0.0:
        room = (max_speed - abs(speed)) / (TAPER * max_speed)
        u *= max(0.0, min(1.0, room))
    return u


class ReactionWheels(StatePart):
    """The stack's reaction wheels: states Ω_i (rad/s, relative to the body) then the rotor
    angles θ_i (rad, θ̇ = Ω, for refuel/wheels' position), in scenario order; the motor
    command (N·m) is held between calls to ``command``. Methods take the states as y."""

    name = 'wheels'
    rotor = True

    def __init__(self, wheels):
        self.specs = tuple(wheels)
        self.names = tuple(w.name for w in self.specs)
        self.n = len(self.specs)
        self.state_size = 2 * self.n
        self.commanded = (0.0,) * self.n
        self._axes = tuple(tuple(float(c) for c in w.axis) for w in self.specs)
        self._inertia = tuple(float(w.inertia) for w in self.specs)
        # Σ J e eᵀ (6-tuple): the rotors' spin inertia, constant
        self._spin_inertia = tuple(
            sum(j * e[a] * e[b] for e, j in zip(self._axes, self._inertia))
            for a, b in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)))
        self._net = (0.0,) * self.n
        self._drive = tuple((w.max_speed, TAPER * w.max_speed, w.coulomb, w.viscous)
                            for w in self.specs)

    def initial_state(self):
        return tuple(float(w.initial_speed) for w in self.specs) + (0.0,) * self.n

    def reset(self):
        self.command((0.0,) * self.n)

    def command(self, torques):
        """Hold motor torques (N·m per wheel, scenario order), clamped to ±max_torque;
        returns the held values."""
        self.commanded = tuple(max(-w.max_torque, min(w.max_torque, float(u)))
                               for w, u in zip(self.specs, torques))
        return self.commanded

    def mode(self):  # the held command: a sample taken later shows the command of its time
        return self.commanded

    def set_mode(self, mode):
        self.commanded = mode

    def applied(self, y):
        """Motor torque each drive applies at speeds y (N·m)."""
        return tuple(motor_torque(u, s, w.max_torque, w.max_speed)
                     for u, s, w in zip(self.commanded, y, self.specs))

    def net(self, y):
        """Motor torque less friction on each rotor (N·m): ``motor_torque`` and
        ``friction_torque`` written out (this runs at every integrator stage; the held
        command is already within ±max_torque)."""
        out = []
        for u, s, (w_max, band, coulomb, viscous) in zip(self.commanded, y, self._drive):
            if u * s > 0.0:
                room = (w_max - abs(s)) / band
                if room < 1.0:
                    u = u * room if room > 0.0 else 0.0
            out.append(u - coulomb * math.tanh(s / FRICTION_SPEED) - viscous * s)
        return out

    def momentum(self, inst, y):
        hx = hy = hz = 0.0
        for (ex, ey, ez), j, s in zip(self._axes, self._inertia, y):
            hx, hy, hz = hx + j * s * ex, hy + j * s * ey, hz + j * s * ez
        return (hx, hy, hz)

    def terms(self, inst, y):
        net = self.net(y)
        tx = ty = tz = hx = hy = hz = 0.0
        for (ex, ey, ez), j, s, u in zip(self._axes, self._inertia, y, net):
            tx, ty, tz = tx + u * ex, ty + u * ey, tz + u * ez
            hx, hy, hz = hx + j * s * ex, hy + j * s * ey, hz + j * s * ez
        self._net = net
        return Terms(h=(hx, hy, hz), hdot0=ZERO, inertia_shift=self._spin_inertia,
                     torque_shift=(tx, ty, tz), back=self._back)

    def _back(self, w_dot, scale, impulse=False):
        """Ω̇_i = (u_i − f_i) / J_i − e_i · ω̇ for the net torques of the last ``terms``; over
        an instant (a step of ṁ) the rotors' absolute spin is kept: ΔΩ_i = −e_i · Δω."""
        wx, wy, wz = w_dot
        return tuple((0.0 if impulse else u / j) - (ex * wx + ey * wy + ez * wz)
                     for (ex, ey, ez), j, u in zip(self._axes, self._inertia, self._net))

    @property
    def spin_inertia(self):
        """Σ J e eᵀ (6-tuple, kg·m²)."""
        return self._spin_inertia

    def gyrostat(self, omega, y):
        """(−ω × h − Σ (u − f) e, net torques): what the rotors add to the right-hand side of
        the hub's equation once their spin inertia is taken out of I_C (``rates``)."""
        net = self.net(y)
        tx = ty = tz = hx = hy = hz = 0.0
        for (ex, ey, ez), j, s, u in zip(self._axes, self._inertia, y, net):
            tx, ty, tz = tx + u * ex, ty + u * ey, tz + u * ez
            hx, hy, hz = hx + j * s * ex, hy + j * s * ey, hz + j * s * ez
        wx, wy, wz = omega
        return (-(wy * hz - wz * hy) - tx, -(wz * hx - wx * hz) - ty,
                -(wx * hy - wy * hx) - tz), net

    def rates(self, w_dot, y, net):
        """(Ω̇..., θ̇...) for the hub's ω̇ and the net torques of ``gyrostat``."""
        self._net = net
        return self._back(w_dot, 0.0) + tuple(y[:self.n])

    def derivative(self, y, accelerations):
        return tuple(accelerations) + tuple(y[:self.n])

    def jumped(self, y, jumps):
        return tuple(s + d for s, d in zip(y, jumps)) + tuple(y[self.n:])

    def energy(self, inst, y):
        return self.kinetic(inst, y), 0.0

    def outputs(self, inst, y):
        speeds = tuple(y[:self.n])
        return {'wheel_speed': speeds,
                'wheel_angle': tuple(math.remainder(a, 2.0 * math.pi) for a in y[self.n:]),
                'wheel_torque': self.applied(speeds), 'wheel_names': self.names}

    def labels(self):
        return tuple(f'wheel {n} speed' for n in self.names) \
            + tuple(f'wheel {n} angle' for n in self.names)

    def kinetic(self, inst, y):
        """Rotor energy beyond ½ ωᵀ I_C ω (J): Σ J Ω (e·ω) + ½ J Ω²."""
        wx, wy, wz = inst.omega
        return sum(w.inertia * s * (w.axis[0] * wx + w.axis[1] * wy + w.axis[2] * wz)
                   + 0.5 * w.inertia * s * s for w, s in zip(self.specs, y))
