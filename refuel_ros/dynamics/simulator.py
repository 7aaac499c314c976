"""The Simulator: owns the stack's state and advances it; nothing here knows about ROS.

Inputs: a flow-rate command (kg/s, donor -> receiver, clamped to the scenario's limits) and a
control torque (N·m about the COM, stack axes, held constant between commands). Two ways to
advance:

* ``step(dt)``: one fixed RK4 step (what sim_node does each tick);
* ``advance(duration, ...)``: adaptive DOP853 to tight tolerances (offline runs).

State: (q, ω, x) without an orbit; (q, ω, x, r, v) with one, r and v the COM position and
velocity in eci integrated under gravity and the environment's forces. Disturbance torques are
evaluated at every integrator stage. Both integrators stop the flow exactly when a tank limit or
the scenario's amount is reached: ṁ is constant between commands, so x(t) is linear and the
event time is solved in closed form, the step is split there and x is set to the bound
(PHYSICS.md §2 check 12). Thruster firing windows are breakpoints of the adaptive run too.
"""
import math

import numpy as np
from scipy.integrate import solve_ivp

from ..actuators.thrusters import Thrusters
from ..actuators.wheels import ReactionWheels
from ..environment.model import Environment
from ..environment.orbit import (
    R_EARTH, elements_to_state, gravity, lvlh_rows, lvlh_to_eci)
from ..errors import InputError, SimulationError
from ..sensors.suite import Truth
from .effectors import Coupling, Instant, Slosh, TransferLine
from .vec import add, cross, norm, scale, sub
from .eom import InertiaPolynomial, inverse6, quaternion_rate, rates, rk4_step
from .mass import TransferInertia
from .output import Sample, Trajectory
from .rotation import (
    euler321_of_rows, euler321_to_matrix, matrix_to_quat, quat_rows, times_vector,
    transpose_times, transpose_times_vector)
from .stack import FlowLimits, mass_model, slosh_labels, slosh_masses, transfer_path

ZERO = (0.0, 0.0, 0.0)
# Beyond these the state is no spacecraft's: the run stops with a SimulationError rather than
# integrate into overflow (or, adaptively, shrink its step for ever).
OMEGA_LIMIT = 1e3  # rad/s, any axis (about 10 000 rpm)
ORBIT_RADIUS_MAX = 1e9  # m (the Moon is at 3.8e8)
SLOSH_LIMIT = 1e3  # m/s: a slosh rate for set_state beyond any tank's (the reach is per tank)
# DOP853 defaults: one advance over a full transfer keeps the torque-free H drift below 1e-10
# relative however the run is chunked (3e-11 measured over every mission case; 1e-10 gave 4e-10).
RTOL, ATOL = 1e-11, 1e-14
ARITHMETIC = (ZeroDivisionError, OverflowError, ValueError)  # from math on absurd values


def _finite_vector(value, what, size=3):
    try:
        v = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise InputError(f'{what}: expected {size} numbers, got {value!r}') from None
    if len(v) != size or not all(math.isfinite(c) for c in v):
        raise InputError(f'{what}: expected {size} finite numbers, got {value!r}')
    return v


class Simulator:
    """State and integration of one docked stack built from a validated Scenario."""

    def __init__(self, scenario):
        self.scenario = scenario
        self.model = mass_model(scenario)
        self.limits = FlowLimits.from_scenario(scenario)
        self.environment = Environment(scenario) if scenario.orbit else None
        self.tank_names = tuple(t.name for t in scenario.tanks)
        donor = scenario.tank_index(scenario.transfer.source)
        receiver = scenario.tank_index(scenario.transfer.target)
        fuel0 = np.array([t.fuel for t in scenario.tanks])
        direction = np.zeros(len(self.tank_names))
        direction[[donor, receiver]] = (-1.0, 1.0)
        self._fuel0, self._fuel_direction = tuple(fuel0.tolist()), tuple(direction.tolist())
        self.transfer_inertia = TransferInertia.from_model(self.model, fuel0, donor, receiver)
        self._poly = InertiaPolynomial(self.transfer_inertia)
        props = self.model.properties(fuel0)
        self.total_mass = float(props.mass)
        self._com0 = tuple(props.com.tolist())
        self._shift = (self.model.tank_position[receiver]
                       - self.model.tank_position[donor]) / props.mass
        self._com_shift = tuple(self._shift.tolist())
        self.ramp_s = scenario.transfer.ramp_s
        self.line, self.slosh = self._effectors(scenario, fuel0, direction, (donor, receiver))
        self.wheels = ReactionWheels(scenario.wheels) if scenario.wheels else None
        self.wheel_names = self.wheels.names if self.wheels else ()
        self.rcs = Thrusters(scenario.rcs, list(self.tank_names), self.model.tank_position,
                             self.model.tank_unit_inertia, (donor, receiver)) \
            if scenario.rcs else None
        self.rcs_names = self.rcs.names if self.rcs else ()
        # the thrusters first: the others' terms need the COM of what the burn leaves
        self._coupling = Coupling(e for e in (self.rcs, self.slosh, self.line, self.wheels)
                                  if e is not None)
        self._fast = self.line is None and self.slosh is None and self.wheels is None \
            and self.rcs is None
        self._gyrostat = self.wheels is not None and self.line is None and self.slosh is None \
            and self.rcs is None
        self._orbit_size = 6 if scenario.orbit else 0
        self._eff = 8 + self._orbit_size  # effector states: burned propellant or slosh, wheels
        self._wheel_at = self._eff + (self.slosh.state_size if self.slosh else 0) \
            + (self.rcs.state_size if self.rcs else 0)
        self.slosh_labels = slosh_labels(scenario) if self.slosh else ()
        self._breaks = sorted({t for th in scenario.thrusters for w in th.schedule for t in w})
        self.reset()

    def _effectors(self, scenario, fuel0, direction, flowing):
        """The line (None when h_rel ≡ 0: collinear, the thesis's case) and the slosh masses."""
        line = TransferLine(transfer_path(scenario))
        if not (any(line.lever(self._com0)) or any(cross(self._com_shift, line.span))
                or scenario.rcs):  # a burn moves the COM off the line
            line = None  # exactly zero at every fill: keep the thesis's equations bit for bit
        masses = slosh_masses(scenario)
        slosh = Slosh(masses, fuel0, direction, self.model.tank_position,
                      self.model.tank_unit_inertia, flowing, self._shift) if masses else None
        return line, slosh

    # ----------------------------------------------------------------------------- state

    def reset(self):
        """Back to the scenario's initial state and inputs."""
        att = self.scenario.attitude
        r_nb = euler321_to_matrix(*att.euler_321)
        omega = np.array(att.angular_velocity)
        orbit_state = ()
        if self.scenario.orbit is not None:
            o = self.scenario.orbit
            r, v = elements_to_state(o.semi_major_axis, o.eccentricity, o.inclination, o.raan,
                                     o.arg_perigee, o.true_anomaly)
            r_nl = lvlh_to_eci(r, v)
            if att.frame == 'lvlh':
                r_nb = r_nl @ r_nb
            if att.rate_frame == 'lvlh':  # add the LVLH frame's own rate, h/r² about −y_lvlh
                h = np.linalg.norm(np.cross(r, v))
                omega = omega + r_nb.T @ r_nl @ np.array([0.0, -h / np.dot(r, r), 0.0])
            orbit_state = r + v
        self.t = 0.0
        self._clock = (0.0, None, 0)  # fixed steps: t = base + k·dt, not a running sum
        effector_state = self._coupling.initial_state()
        if self.wheels is not None:
            self.wheels.command((0.0,) * len(self.wheel_names))
        self._state = tuple(matrix_to_quat(r_nb).tolist()) + tuple(omega.tolist()) + (0.0,) \
            + orbit_state + effector_state
        rate = self.scenario.transfer.rate
        # With a ramp the valve opens at t = 0; without one the flow already runs.
        self._ramp = (0.0, 0.0 if self.ramp_s > 0.0 else rate, rate)
        self.flow_command = rate
        self.control_torque = ZERO
        self.events = []  # (t, reason) each time the flow stopped at a limit
        self.rcs_events = []  # (t, 'thruster tank rcs empty')
        self._offs = []  # (t, thruster index): when the firing thrusters stop
        self.firings = 0  # thruster firings commanded (one per thruster and command)
        if self.rcs is not None:
            self.rcs.firing = [False] * len(self.rcs_names)
        self.shadow_events = []  # (t, 'umbra entry' ...) located by adaptive runs
        self._side = {}  # shadow boundary -> +1 on the sunlit side, -1 beyond it

    @property
    def quaternion(self):
        """q_{eci<-stack}, (4,) scalar first."""
        return np.array(self._state[:4])

    @property
    def omega(self):
        """Angular velocity (3,) rad/s of stack w.r.t. eci, stack axes."""
        return np.array(self._state[4:7])

    @property
    def transferred(self):
        """Net mass (kg) moved from donor to receiver since t = 0."""
        return self._state[7]

    @property
    def fuel(self):
        """Propellant per tank (nt,) kg, in scenario order."""
        return np.array(self._fuel_of(self._state))

    def _fuel_of(self, state):
        fuel = [f + state[7] * d for f, d in zip(self._fuel0, self._fuel_direction)]
        if self.rcs is not None:
            for k, b in zip(self.rcs.tanks, state[self._eff:self._eff + self.rcs.state_size]):
                fuel[k] -= b
        return tuple(fuel)

    @property
    def mass(self):
        """Total mass now (kg): less than at t = 0 by the propellant the thrusters burned."""
        return self.total_mass - sum(self._burned(self._state))

    def _burned(self, state):
        return state[self._eff:self._eff + self.rcs.state_size] if self.rcs else ()

    @property
    def flow_rate(self):
        """Flow (kg/s) that runs now: the clamped (ramped) command, or 0 at a reached limit."""
        return self._segment(self.t, self.transferred)[0]

    @property
    def flow_stop_reason(self):
        """Why the commanded flow cannot run ('donor empty', ...), or None."""
        return self.limits.bound_reached(self.flow_command, self.transferred)

    @property
    def slosh_state(self):
        """Slosh displacements (m) then rates (m/s), in the order of ``slosh_labels``."""
        return np.array(self._state[self._eff:self._eff + self.slosh.state_size]
                        if self.slosh else ())

    @property
    def wheel_speeds(self):
        """Wheel speeds relative to the body (rad/s), in the order of ``wheel_names``."""
        return np.array(self._state[self._wheel_at:self._wheel_at + len(self.wheel_names)])

    @property
    def wheel_angles(self):
        """Rotor angles (rad, relative to the body, unwrapped) since t = 0."""
        return np.array(self._state[self._wheel_at + len(self.wheel_names):])

    def set_state(self, quaternion=None, omega=None, transferred=None, slosh=None,
                  wheel_speeds=None):
        """Overwrite parts of the state: q_{eci<-stack} (4,), ω (3,) rad/s, x (kg), slosh
        displacements then rates (m, m/s) in the order of ``slosh_labels``, wheel speeds
        (rad/s) in the order of ``wheel_names``."""
        q = self.quaternion if quaternion is None else np.array(
            _finite_vector(quaternion, 'quaternion', 4))
        if not np.linalg.norm(q) > 0.0:
            raise InputError('quaternion must not be zero')
        w = self._state[4:7] if omega is None else _finite_vector(omega, 'angular velocity')
        x = self.transferred if transferred is None else float(transferred)
        if not self.limits.low <= x <= self.limits.high:
            raise InputError(f'transferred mass {x} kg outside [{self.limits.low}, '
                             f'{self.limits.high}] kg')
        effector = self._state[self._eff:self._wheel_at]
        if slosh is not None:
            effector = _finite_vector(slosh, 'slosh state', len(self.slosh_labels))
            problem = self._out_of_bounds(self._state[:self._eff] + effector)
            if problem or max(map(abs, effector), default=0.0) > SLOSH_LIMIT:
                raise InputError(f'slosh state {list(effector)}: {problem or "too fast"}')
        n = len(self.wheel_names)
        speeds = self._state[self._wheel_at:]
        if wheel_speeds is not None:
            speeds = _finite_vector(wheel_speeds, 'wheel speeds', len(self.wheel_names))
            for spec, v in zip(self.scenario.wheels, speeds):
                if abs(v) > spec.max_speed:
                    raise InputError(f'wheel {spec.name!r} speed {v:g} rad/s beyond its '
                                     f'max_speed {spec.max_speed:g} rad/s')
            speeds = tuple(speeds) + self._state[self._wheel_at + n:]
        effector += speeds
        self._state = tuple((q / np.linalg.norm(q)).tolist()) + tuple(w) + (x,) \
            + self._state[8:self._eff] + tuple(effector)

    # ----------------------------------------------------------------------------- inputs

    def set_flow_rate(self, rate):
        """Command a flow (kg/s); returns the clamped command. Non-finite raises InputError.

        With ``transfer.ramp_s`` the applied flow moves linearly to it over ramp_s seconds;
        without, it steps, and the line's momentum jump is applied as an impulse."""
        rate = float(rate)
        if not math.isfinite(rate):
            raise InputError(f'flow rate must be finite, got {rate}')
        before = self.flow_rate
        self._ramp = (self.t, self._raw(self.t), self.limits.clamp(rate))
        self.flow_command = self._ramp[2]
        self._jump(self.flow_rate - before)
        return self.flow_command

    def set_control_torque(self, torque):
        """Control torque (3,) N·m about the COM in stack axes, held until replaced."""
        self.control_torque = _finite_vector(torque, 'control torque')

    def set_wheel_torques(self, torques):
        """Motor torques (N·m) per wheel in the order of ``wheel_names``, held until replaced;
        returns them clamped to each wheel's max_torque."""
        if self.wheels is None:
            raise InputError('this scenario has no reaction wheels (actuators.reaction_wheels)')
        return self.wheels.command(_finite_vector(torques, 'wheel torques',
                                                  len(self.wheel_names)))

    def fire(self, on_times):
        """Fire the RCS thrusters (``rcs_names`` order) from now for on_times s each (0: not);
        each stops at the end of its on-time or when its tank runs dry, whichever is first.
        Returns the on-times applied (0 for a thruster whose tank is empty)."""
        if self.rcs is None:
            raise InputError('this scenario has no thrusters (actuators.thrusters)')
        times = _finite_vector(on_times, 'thruster on-times', len(self.rcs_names))
        if min(times) < 0.0:
            raise InputError(f'thruster on-times must be >= 0 s, got {list(times)}')
        fuel = self.fuel
        applied = tuple(v if v > 0.0 and fuel[self.rcs.tanks[k]] > 0.0 else 0.0
                        for v, k in zip(times, self.rcs.tank_of))
        self.firings += sum(1 for v in applied if v > 0.0)
        self._switch([v > 0.0 for v in applied])
        self._offs = sorted((self.t + v, j) for j, v in enumerate(applied) if v > 0.0)
        return applied

    @property
    def firing_plan(self):
        """[(thruster index, sim time its firing ends)] of the thrusters firing now."""
        return [(j, t) for t, j in self._offs]

    def thruster_torques(self):
        """Each RCS thruster's torque when it fires (N·m about the COM now, stack axes)."""
        s = self._state
        inst = self._instant(s, self.flow_rate, 0.0)
        self._coupling.adjust(inst, s[self._eff:])
        return [cross(sub(spec.position, inst.com), scale(-spec.thrust, spec.direction))
                for spec in self.rcs.specs]

    def _switch(self, firing):
        """Set which thrusters fire. ṁ_j steps, and with it the feed lines' momentum: applied
        as the impulse that keeps the whole momentum continuous (``_kick``)."""
        old = self.rcs.firing
        if list(firing) == list(old):
            return
        s = self._state
        inst = self._instant(s, self.flow_rate, 0.0)
        self._coupling.adjust(inst, s[self._eff:])
        com = inst.com
        dh = ZERO
        for j, (was, now) in enumerate(zip(old, firing)):
            if was != now:
                dh = add(dh, scale(1.0 if now else -1.0, self.rcs.feed_momentum(com, j)))
        self.rcs.firing = list(firing)
        self._kick(dh)

    def _kick(self, dh):
        """Apply a step dh (N·m·s, stack axes) of the effectors' momentum over an instant:
        Δω = −(I_C − Σ G B⁻¹ R)⁻¹ dh, and the effectors' own jumps (effectors.Coupling)."""
        if any(dh):
            def solve(inst, terms):
                return self._coupling.kick(inst, terms, dh)
            self._impulse(self.flow_rate, solve)

    def _impulse(self, mdot, solve):
        """Apply the jumps solve(inst, terms) -> (Δω, [Δ effector rates]) of an impulse, with
        the effectors' terms at flow mdot; the attitude and the positions do not move."""
        s = self._state
        y = s[self._eff:]
        inst = self._instant(s, mdot, 0.0)
        self._coupling.adjust(inst, y)
        d_omega, jumps = solve(inst, self._coupling.terms(inst, y))
        self._state = s[:4] + add(s[4:7], d_omega) + s[7:self._eff] \
            + self._coupling.jumped(y, jumps)

    def _rcs_break(self):
        """Sim time of the next thruster switch: an on-time's end or a tank running dry."""
        if self.rcs is None or not any(self.rcs.firing):
            return math.inf
        t = self._offs[0][0] if self._offs else math.inf
        fuel = self.fuel
        for k, m in zip(self.rcs.tanks, self.rcs.tank_flows()):
            if m > 0.0:
                t = min(t, self.t + fuel[k] / m)
        return t

    def _rcs_switches(self):
        """At a thruster switch: end the on-times due now, stop the thrusters of a dry tank
        (its burned mass set to exactly what it held) and log it."""
        if self.rcs is None or not any(self.rcs.firing):
            return
        firing = list(self.rcs.firing)
        while self._offs and self._offs[0][0] <= self.t + 1e-12:
            firing[self._offs.pop(0)[1]] = False
        fuel = self.fuel
        burned = list(self._burned(self._state))
        for i, (k, m) in enumerate(zip(self.rcs.tanks, self.rcs.tank_flows())):
            if m > 0.0 and fuel[k] <= 1e-12 * max(1.0, self._fuel0[k]):
                burned[i] = self._fuel0[k]
                firing = [f and self.rcs.tank_of[j] != i for j, f in enumerate(firing)]
                self.rcs_events.append((self.t, f'thruster tank {self.tank_names[k]!r} empty'))
        n = self.rcs.state_size
        self._state = self._state[:self._eff] + tuple(burned) + self._state[self._eff + n:]
        self._offs = [(t, j) for t, j in self._offs if firing[j]]
        self._switch(firing)

    # ----------------------------------------------------------------------------- the flow

    def _raw(self, t):
        """The (ramped) command at t, before the tank limits."""
        t0, r0, r1 = self._ramp
        if self.ramp_s <= 0.0 or t >= t0 + self.ramp_s:
            return r1
        return r0 + (r1 - r0) * (t - t0) / self.ramp_s

    def _segment(self, t, x):
        """(ṁ at t, m̈, end of this constant-m̈ piece) with the tank limits applied."""
        t0, r0, r1 = self._ramp
        raw, slope, end = r1, 0.0, math.inf
        if self.ramp_s <= 0.0:  # the common case, a few comparisons per step
            limits = self.limits
            if (r1 > 0.0 and x >= limits.high) or (r1 < 0.0 and x <= limits.low):
                return 0.0, 0.0, end
            return r1, 0.0, end
        if t < t0 + self.ramp_s and r0 != r1:
            raw, slope, end = self._raw(t), (r1 - r0) / self.ramp_s, t0 + self.ramp_s
        up = raw > 0.0 or (raw == 0.0 and slope > 0.0)
        down = raw < 0.0 or (raw == 0.0 and slope < 0.0)
        if (up and x >= self.limits.high) or (down and x <= self.limits.low):
            if slope * raw < 0.0:  # ramping back through zero: free again then
                end = min(end, t - raw / slope)
            return 0.0, 0.0, end
        return raw, slope, end

    def _jump(self, change):
        """Apply a step of change kg/s in ṁ as the impulse that keeps R(I_C ω + Σh) continuous
        (effectors.Coupling.impulse); the attitude and the slosh positions do not move."""
        if change != 0.0 and not self._fast:
            self._impulse(0.0, lambda inst, terms: self._coupling.impulse(inst, terms, change))

    # ----------------------------------------------------------------------------- dynamics

    def _com(self, x):
        return tuple(c + x * s for c, s in zip(self._com0, self._com_shift))

    def _instant(self, state, mdot, mddot):
        """The hub (effectors.Instant) for state at flow mdot, mddot, before the effectors."""
        x = state[7]
        inertia, inertia_dot, _ = self._poly.at(x, mdot)
        return Instant(x=x, mdot=mdot, mddot=mddot, omega=tuple(state[4:7]),
                       mass=self.total_mass, com=self._com(x),
                       com_rate=tuple(mdot * c for c in self._com_shift), com_accel=ZERO,
                       com_accel_m=self._com_shift, inertia=inertia, inertia_rate=inertia_dot)

    def _derivative(self, t, state, xdot, env=None):
        """d/dt of the full state (with an orbit): attitude, x, then r and v in eci. env:
        the environment stage (``_environment``) when known already."""
        x = state[7]
        inertia, inertia_dot, inverse = self._poly.at(x, xdot)
        torque, _, orbit = env or self._environment(t, state, quat_rows(_unit(state[:4])),
                                                    _rows(inertia), self._com(x))
        return rates(state, inertia, inertia_dot, inverse, torque) + (xdot,) + orbit

    def _rhs(self, t, state, mdot, slope, env=None):
        """d/dt of the state at flow ṁ and m̈ = slope: the rigid equations when nothing else
        moves (the thesis's), the gyrostat's with wheels alone, else the coupled rows."""
        if self._fast and slope == 0.0:
            if self.environment is not None:
                return self._derivative(t, state, mdot, env)
            inertia, inertia_dot, inverse = self._poly.at(state[7], mdot)
            return rates(state, inertia, inertia_dot, inverse, self.control_torque) + (mdot,)
        if self._gyrostat and slope == 0.0:
            return self._gyrostat_derivative(t, state, mdot, env)
        return self._coupled(t, state, mdot, slope, env)

    def _gyrostat_derivative(self, t, state, xdot, env=None):
        """d/dt of the state when reaction wheels are the only effector and ṁ is constant:
        the rigid ``rates`` with the rotors' spin inertia taken out of I_C and their momentum
        and torques on the right-hand side (actuators/wheels.py). The same equations as
        ``_coupled`` (test_wheels.py checks them equal) at less than half its cost."""
        x = state[7]
        inertia, inertia_dot, _ = self._poly.at(x, xdot)
        torque, orbit = self.control_torque, ()
        if self.environment is not None:
            torque, _, orbit = env or self._environment(
                t, state, quat_rows(_unit(state[:4])), _rows(inertia), self._com(x))
        y = state[self._wheel_at:]
        shift, net = self.wheels.gyrostat(state[4:7], y)
        torque = (torque[0] + shift[0], torque[1] + shift[1], torque[2] + shift[2])
        free = inverse6(tuple(a - b for a, b in zip(inertia, self.wheels.spin_inertia)))
        body = rates(state, inertia, inertia_dot, free, torque)
        return body + (xdot,) + orbit + self.wheels.rates(body[4:7], y, net)

    def _environment(self, t, state, r_nb, inertia_rows, com, mass=None, push=ZERO):
        """(control + environment torque, total force (both stack axes), ṙ and v̇ in eci) at
        one integrator stage of a run with an orbit; push: the thrusters' force (N, stack),
        mass: what the stack weighs now (kg)."""
        r, v = state[8:11], state[11:14]
        forces, torques, _ = self.environment.evaluate(t, r, v, r_nb, inertia_rows, com,
                                                       self._plumes())
        torque, force = self.control_torque, push
        for name in torques:
            torque = tuple(a + b for a, b in zip(torque, torques[name]))
            force = tuple(a + b for a, b in zip(force, forces[name]))
        f_eci = times_vector(r_nb, force)
        inverse = 1.0 / (mass or self.total_mass)
        return torque, force, tuple(v) + tuple(
            a + f * inverse for a, f in zip(gravity(r, j2=self.scenario.orbit.j2), f_eci))

    def _plumes(self):
        """The RCS thrusters firing now (their plumes impinge with ``plume``)."""
        if self.rcs is None:
            return ()
        return tuple(s for s, on in zip(self.rcs.specs, self.rcs.firing) if on)

    def _environment_of(self, sample):
        """``_environment``'s result from a Sample of this instant (its torques and forces)."""
        torque = sub(sample.torques['total'], sample.torques['mass_flow'])
        force = sample.forces['total']
        r, v = sample.position, sample.velocity
        f_eci = times_vector(quat_rows(sample.quaternion), force)
        g = gravity(r, j2=self.scenario.orbit.j2)
        return torque, force, tuple(v) + tuple(a + f / sample.mass for a, f in zip(g, f_eci))

    def _coupled(self, t, state, mdot, mddot, env=None):
        """d/dt of the state with effectors (or a ramp): the coupled rows of effectors.py."""
        inst = self._instant(state, mdot, mddot)
        y = state[self._eff:]
        self._coupling.adjust(inst, y)
        q = _unit(state[:4])
        torque, orbit = self.control_torque, ()
        push = extra = ZERO
        if self.rcs is not None:
            push, thrust, jet = self.rcs.loads(inst)
            extra = add(thrust, jet)
        if env is not None:  # a Sample's torques: the thrusters' already in
            torque, force, orbit = env
        elif self.environment is not None:
            torque, force, orbit = self._environment(t, state, quat_rows(q), _rows(inst.inertia),
                                                     inst.com, inst.mass, push)
        if self.environment is not None:
            inst.accel = tuple(f / inst.mass for f in force)
        if env is None:
            torque = add(torque, extra)
        terms = self._coupling.terms(inst, y)
        w_dot, accelerations = self._coupling.accelerations(inst, terms, torque)
        effector_rates = ()
        for e, ye, a in zip(self._coupling.effectors, self._coupling.split(y), accelerations):
            effector_rates += e.derivative(ye, a)
        return quaternion_rate(q, state[4:7]) + w_dot + (mdot,) + orbit + effector_rates

    def _rk4(self, h, seg):
        """One RK4 step of h seconds on the flow piece seg = (t0, ṁ(t0), m̈)."""
        t0, rate, slope = seg
        if self._fast and slope == 0.0 and self.environment is None:
            self._state = rk4_step(self._state, h, rate, self.control_torque, self._poly)
            return
        t, s = self.t, self._state

        def f(ti, y):
            return self._rhs(ti, y, rate + slope * (ti - t0), slope)
        k1 = f(t, s)
        k2 = f(t + 0.5 * h, _axpy(s, 0.5 * h, k1))
        k3 = f(t + 0.5 * h, _axpy(s, 0.5 * h, k2))
        k4 = f(t + h, _axpy(s, h, k3))
        new = tuple(y + h / 6.0 * (a + 2.0 * (b + c) + d)
                    for y, a, b, c, d in zip(s, k1, k2, k3, k4))
        x = s[7] + h * (rate + slope * (t - t0)) + 0.5 * slope * h * h
        self._state = _unit(new[:4]) + new[4:7] + (x,) + new[8:]

    # ----------------------------------------------------------------------------- stepping

    def step(self, dt):
        """Advance dt seconds with one RK4 step (split at flow-limit events and ramp ends).
        Successive steps of one dt land exactly on base + k·dt."""
        before = self.t, self._state, self._clock
        base, step_dt, k = self._clock
        if step_dt != dt:
            base, step_dt, k = self.t, dt, 0
        t_end = base + (k + 1) * dt
        try:
            while t_end - self.t > 1e-12 * dt:
                rate, slope, seg_end = self._segment(self.t, self.transferred)
                t_hit = self.limits.time_to_bound(rate, self.transferred, slope)
                h = min(t_end - self.t, t_hit, seg_end - self.t, self._rcs_break() - self.t)
                self._rk4(h, (self.t, rate, slope))
                self.t = t_end if h == t_end - self.t else self.t + h
                if t_hit <= h:
                    self._stop_at_bound(rate + slope * h, self.t)
                self._rcs_switches()
            self.t = t_end
            self._clock = (base, step_dt, k + 1)
            problem = self._out_of_bounds(self._state)
        except ARITHMETIC + (np.linalg.LinAlgError,) as exc:
            problem = f'{type(exc).__name__} ({exc})'
        if problem:
            self.t, self._state, self._clock = before  # keep the last good state
            self._stop(problem, before[0])

    def advance(self, duration, sample_period, rtol=RTOL, atol=ATOL):
        """Integrate adaptively (DOP853) for duration s and return the Trajectory sampled every
        sample_period s from the current time (both ends included)."""
        n = int(math.floor(duration / sample_period + 1e-9))
        end = self.t + duration
        times = self.t + sample_period * np.arange(n + 1)
        if times[-1] < end - 1e-9:
            times = np.append(times, end)
        else:
            times[-1] = end  # exactly: chunked runs land on their targets
        samples = [], [], [], [], []
        self._clock = (self.t, None, 0)
        while True:
            rate, slope, ramp_end = self._segment(self.t, self.transferred)
            t_bound = self.t + self.limits.time_to_bound(rate, self.transferred, slope)
            t_break = next((b for b in self._breaks if b > self.t), math.inf)
            seg_end = min(times[-1], t_bound, t_break, ramp_end, self._rcs_break())
            # a sample at the instant the flow stops shows the flow after the stop, also
            # when it ends the run (a chunked run then equals one advance)
            last = seg_end >= times[-1] and t_bound > seg_end
            mask = (times >= self.t) & ((times <= seg_end) if last else (times < seg_end))
            t0 = self.t
            self._integrate(seg_end, (t0, rate, slope), times[mask], rtol, atol, samples)
            if t_bound <= seg_end:
                self._stop_at_bound(rate + slope * (self.t - t0), self.t)
            self._rcs_switches()
            if last:
                break
        self._clock = (self.t, None, 0)
        return self.trajectory(*samples)

    def run_fixed(self, duration, dt, sample_period):
        """Fixed-step RK4 for duration s; Trajectory sampled every sample_period s (a multiple
        of dt), both ends included."""
        every = sample_period / dt
        if abs(every - round(every)) > 1e-9 or round(every) < 1:
            raise InputError(f'sample period {sample_period} s must be a multiple of the step '
                             f'{dt} s')
        every = int(round(every))
        steps = int(round(duration / dt))
        samples = [], [], [], [], []
        self._append(samples, self.t, self._state, self.flow_rate)
        for k in range(1, steps + 1):
            self.step(dt)
            if k % every == 0 or k == steps:
                self._append(samples, self.t, self._state, self.flow_rate)
        return self.trajectory(*samples)

    def _integrate(self, t_end, seg, t_eval, rtol, atol, samples):
        """DOP853 from self.t to t_end on one flow piece; appends samples at t_eval. Shadow
        boundaries are located as terminal events and the integration restarts there, so no
        step straddles a switch of the SRP."""
        t0, rate, slope = seg
        pending = t_eval
        if t_end <= self.t:
            for _ in pending:
                self._append(samples, self.t, self._state, rate + slope * (self.t - t0))
            return
        while self.t < t_end:
            events = self._events()
            grid = np.append(pending[pending < t_end], t_end)  # t_end last, requested or not
            sol = solve_ivp(self._ivp_rhs, (self.t, t_end), np.array(self._state),
                            method='DOP853', t_eval=grid, rtol=rtol, atol=atol, args=(seg,),
                            events=events or None)
            if not sol.success:
                raise RuntimeError(f'integration failed at t = {self.t:g} s: {sol.message}')
            if sol.status == 1:  # a shadow boundary
                which = next(i for i, te in enumerate(sol.t_events) if len(te))
                stop, y_end = float(sol.t_events[which][0]), sol.y_events[which][0]
                kind = events[which].kind
                self._side[kind] = -self._side[kind]
                self.shadow_events.append((stop, self.environment.shadow_name(
                    kind, self._side[kind] > 0)))
                done = np.count_nonzero(np.asarray(sol.t) < stop)
            else:
                stop, y_end, done = t_end, sol.y[:, -1], len(pending)
            for ti, y in zip(np.asarray(sol.t)[:done], np.asarray(sol.y).T[:done]):
                self._append(samples, ti, y, rate + slope * (ti - t0))
            pending = pending[done:]
            y_end = tuple(y_end.tolist())
            self._state = _unit(y_end[:4]) + y_end[4:]
            self.t = stop

    def _events(self):
        """solve_ivp events for the shadow boundaries, each armed for its next crossing only
        (a restart sits on the boundary it just crossed)."""
        if self.environment is None or 'srp' not in self.environment.sources:
            return []
        out = []
        for kind, g in self.environment.shadow_functions().items():
            if kind not in self._side:
                self._side[kind] = 1.0 if g(self.t, self._state[8:11]) >= 0.0 else -1.0

            def event(t, y, seg, g=g):
                return g(t, y[8:11])
            event.terminal, event.direction, event.kind = True, -self._side[kind], kind
            out.append(event)
        return out

    def _ivp_rhs(self, t, y, seg):
        state = tuple(y.tolist())
        t0, rate, slope = seg
        mdot = rate + slope * (t - t0)
        try:
            out = self._rhs(t, state, mdot, slope)
        except ARITHMETIC + (np.linalg.LinAlgError,) as exc:
            self._stop(f'{type(exc).__name__} ({exc})', t)
        total = sum(out)
        problem = self._out_of_bounds(state) or (
            'a derivative is not finite' if total - total != 0.0 else None)
        if problem:  # stop at once: DOP853 would shrink its step for ever
            self._stop(problem, t)
        return np.array(out)

    def _out_of_bounds(self, state):
        """Why state is no spacecraft's (non-finite, spinning past OMEGA_LIMIT, orbit in the
        ground or past ORBIT_RADIUS_MAX), or None. A few adds per step."""
        total = sum(state)
        if total - total != 0.0:  # NaN or inf somewhere (inf - inf is NaN)
            names = ['q_w', 'q_x', 'q_y', 'q_z', 'omega_x', 'omega_y', 'omega_z', 'transferred']
            names += ['r_x', 'r_y', 'r_z', 'v_x', 'v_y', 'v_z'][:self._orbit_size]
            names += [f'burned {self.tank_names[k]}' for k in (self.rcs.tanks if self.rcs else ())]
            names += ['slosh ' + label for label in self.slosh_labels]
            names += [f'wheel {n} speed' for n in self.wheel_names]
            names += [f'wheel {n} angle' for n in self.wheel_names]
            bad = [n for n, v in zip(names, state) if not math.isfinite(v)]
            return f'{", ".join(bad[:3])} not finite'
        w = max(abs(state[4]), abs(state[5]), abs(state[6]))
        if w > OMEGA_LIMIT:
            return f'angular rate {w:.3g} rad/s beyond {OMEGA_LIMIT:g} rad/s'
        if self._orbit_size:
            r = math.sqrt(state[8] ** 2 + state[9] ** 2 + state[10] ** 2)
            if r < R_EARTH:
                return f'the orbit reached the ground (|r| = {r / 1e3:.1f} km)'
            if r > ORBIT_RADIUS_MAX:
                return f'the orbit left for deep space (|r| = {r:.3g} m)'
        if self.slosh is not None:
            s, _ = self.slosh.displacements(state[self._eff:])
            for (sx, sy, sz), mass in zip(s, self.slosh.masses):
                far = math.sqrt(sx * sx + sy * sy + sz * sz)
                if far > mass.reach:
                    return (f'the slosh mass of tank {self.tank_names[mass.tank]!r} moved '
                            f'{far:.4g} m from the tank centroid, out of the tank '
                            f'({mass.reach:.4g} m): the spring-mass model no longer holds (a '
                            'frequency too low for the rates, or a fixed step too long for the '
                            'frequency)')
        return None

    def _stop(self, problem, t):
        raise SimulationError(
            f'the run stops after t = {t:.6g} s: {problem}. The scenario or the inputs are '
            'beyond what a spacecraft does (check masses against sizes, thrust, drag); '
            'nothing past this point is written')

    def _append(self, samples, t, y, rate):
        firing = tuple(self.rcs.firing) if self.rcs is not None else ()
        for store, value in zip(samples, (t, y, rate, self.control_torque, firing)):
            store.append(value)

    def _stop_at_bound(self, rate, t):
        """The flow just reached its limit: set x exactly to it, stop the flow (an impulse
        with an off-axis line) and log the event."""
        bound = self.limits.high if rate > 0.0 else self.limits.low
        self._state = self._state[:7] + (bound,) + self._state[8:]
        self._jump(-rate)
        self.events.append((t, self.flow_stop_reason or self.limits.reason(rate)))

    # ----------------------------------------------------------------------------- outputs

    def sensor_truth(self, point=ZERO, sample=None):
        """What sensors sense now (sensors.suite.Truth): ω, q, the Sun direction, and the
        specific force at point (m, stack coordinates, fixed in the structure):

            f = a_ng + ω̇ × ρ + ω × (ω × ρ) − 2 ω × ċ − c̈ − R_NBᵀ (g(r + R_NB ρ) − g(r))

        with ρ = point − c: the COM's non-gravitational acceleration, the point's motion
        relative to the moving COM, and the tidal difference of gravity between them. sample:
        this instant's ``sample()``, whose environment is then not evaluated again."""
        t, s = self.t, self._state
        rate, slope, _ = self._segment(t, s[7])
        inst = self._instant(s, rate, slope)
        self._coupling.adjust(inst, s[self._eff:])
        q = _unit(s[:4])
        r_nb = quat_rows(q)
        env = None
        if self.environment is not None and sample is not None:
            env = self._environment_of(sample)
        d = self._rhs(t, s, rate, slope, env)
        push = self.rcs.loads(inst)[0] if self.rcs is not None else ZERO
        if self.environment is not None:
            push = env[1] if env is not None else self._environment(
                t, s, r_nb, _rows(inst.inertia), inst.com, inst.mass, push)[1]
        w, w_dot = s[4:7], d[4:7]
        c_rate = inst.com_rate
        c_accel = add(inst.com_accel, scale(slope, inst.com_accel_m))
        if self.slosh is not None:
            c_accel = add(c_accel, self.slosh.com_accel(
                s[7], inst.mass, d[self._eff + self.slosh.n:self._wheel_at]))
        rho = sub(point, inst.com)
        force = add(add(cross(w_dot, rho), cross(w, cross(w, rho))),
                    scale(-1.0, add(scale(2.0, cross(w, c_rate)), c_accel)))
        force = add(force, scale(1.0 / inst.mass, push))
        sun = None
        if self.environment is not None:
            r = s[8:11]
            at_point = add(r, times_vector(r_nb, rho))
            j2 = self.scenario.orbit.j2
            tidal = transpose_times_vector(r_nb, sub(gravity(at_point, j2=j2), gravity(r, j2=j2)))
            force = sub(force, tidal)
            to_sun = sub(self.environment.sun(t), r)
            sun = scale(1.0 / norm(to_sun), to_sun)
        return Truth(omega=tuple(w), specific_force=force, quaternion=q, r_nb=r_nb, sun=sun)

    def sample(self):
        """The current state and every derived output (a Sample)."""
        return self._sample(self.t, self._state, self.flow_rate, self.control_torque)

    def trajectory(self, t, states, flows, controls, firings=None):
        """Trajectory of sampled times (N,), states, applied flows (N,), torques and (with
        thrusters) which ones fired at each sample."""
        now = list(self.rcs.firing) if self.rcs is not None else None
        out = []
        for i, (ti, y, r, u) in enumerate(zip(t, states, flows, controls)):
            if now is not None and firings:
                self.rcs.firing = list(firings[i])
            out.append(self._sample(float(ti), tuple(float(c) for c in y), float(r), tuple(u)))
        if now is not None:
            self.rcs.firing = now
        return Trajectory.from_samples(out)

    def _sample(self, t, state, rate, control, euler=euler321_of_rows):
        """Outputs for one state; plain floats throughout (see rotation.py for why). Without
        effectors or an orbit the same lines take arrays for t, rate and each state component
        (study/batch.py: many samples at once) with euler = euler321_of_rows_many."""
        q = _unit(state[:4])
        omega, x = state[4:7], state[7]
        i6, idot6, _ = self._poly.at(x, rate)
        inertia, inertia_rate, com = _rows(i6), _rows(idot6), self._com(x)
        internal = line = ZERO
        kinetic_extra = potential = 0.0
        mass = self.total_mass
        y = state[self._eff:]
        speeds = state[self._wheel_at:self._wheel_at + len(self.wheel_names)]
        angles = state[self._wheel_at + len(self.wheel_names):]
        if not self._fast:
            inst = self._instant(state, rate, 0.0)
            self._coupling.adjust(inst, y)
            inertia, inertia_rate, com = _rows(inst.inertia), _rows(inst.inertia_rate), inst.com
            mass = inst.mass
            internal = self._coupling.internal(inst, y)
            if self.line is not None:
                line = tuple(rate * c for c in self.line.lever(com))
            if self.slosh is not None:
                kinetic_extra = self.slosh.kinetic(inst, y)
                potential = self.slosh.potential(x, y)
            if self.wheels is not None:
                kinetic_extra += self.wheels.kinetic(inst, speeds)
        h_body = times_vector(inertia, omega)
        torques = {'mass_flow': tuple(-c for c in times_vector(inertia_rate, omega)),
                   'control': tuple(control)}
        forces = {'mass_flow': ZERO, 'control': ZERO}
        if self.rcs is not None:
            push, thrust, jet = self.rcs.loads(inst)
            torques.update(thrusters=thrust, jet_damping=jet)
            forces.update(thrusters=push, jet_damping=ZERO)
        r_nb = quat_rows(q)
        shadow = 0.0
        if self.environment is not None:
            position, velocity = tuple(state[8:11]), tuple(state[11:14])
            env_forces, env_torques, shadow = self.environment.evaluate(
                t, position, velocity, r_nb, inertia, com, self._plumes())
            torques.update(env_torques)
            forces.update(env_forces)
            r_frame = transpose_times(lvlh_rows(position, velocity), r_nb)
        else:
            position = velocity = ZERO
            r_frame = r_nb
        torques['total'] = tuple(sum(parts) for parts in zip(*torques.values()))
        forces['total'] = tuple(sum(parts) for parts in zip(*forces.values()))
        rotational = 0.5 * sum(w * h for w, h in zip(omega, h_body))
        return Sample(
            t=t, quaternion=q, omega=tuple(omega), euler_321=euler(r_frame),
            mass=mass, com=com, inertia=inertia, fuel=self._fuel_of(state),
            flow_rate=rate, transferred=x, torques=torques, forces=forces,
            angular_momentum=times_vector(r_nb, tuple(a + b for a, b in zip(h_body, internal))),
            rotational_energy=rotational, kinetic_energy=rotational + kinetic_extra,
            potential_energy=potential, line_momentum=line,
            slosh=tuple(y[:self.slosh.state_size]) if self.slosh else (),
            wheel_speed=tuple(speeds),
            wheel_angle=tuple(math.remainder(a, 2.0 * math.pi) for a in angles),
            wheel_torque=self.wheels.applied(speeds) if self.wheels else (),
            position=position, velocity=velocity, in_shadow=float(shadow),
            tank_names=self.tank_names, slosh_labels=self.slosh_labels,
            wheel_names=self.wheel_names,
            euler_frame='lvlh' if self.environment is not None else 'eci')


def _rows(s):
    """6-tuple (xx, yy, zz, xy, xz, yz) -> 3×3 rows."""
    return ((s[0], s[3], s[4]), (s[3], s[1], s[5]), (s[4], s[5], s[2]))


def _unit(q):
    n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) ** 0.5
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def _axpy(y, a, k):
    return tuple(yi + a * ki for yi, ki in zip(y, k))
