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

from ..environment.model import Environment
from ..environment.orbit import (
    R_EARTH, elements_to_state, gravity, lvlh_rows, lvlh_to_eci)
from ..errors import InputError, SimulationError
from .eom import InertiaPolynomial, rates, rk4_step
from .mass import TransferInertia
from .output import Sample, Trajectory
from .rotation import (
    euler321_of_rows, euler321_to_matrix, matrix_to_quat, quat_rows, times_vector,
    transpose_times)
from .stack import FlowLimits, mass_model

ZERO = (0.0, 0.0, 0.0)
# Beyond these the state is no spacecraft's: the run stops with a SimulationError rather than
# integrate into overflow (or, adaptively, shrink its step for ever).
OMEGA_LIMIT = 1e3  # rad/s, any axis (about 10 000 rpm)
ORBIT_RADIUS_MAX = 1e9  # m (the Moon is at 3.8e8)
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
        self._com_shift = tuple(((self.model.tank_position[receiver]
                                  - self.model.tank_position[donor]) / props.mass).tolist())
        self._breaks = sorted({t for th in scenario.thrusters for w in th.schedule for t in w})
        self.reset()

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
        self._state = tuple(matrix_to_quat(r_nb).tolist()) + tuple(omega.tolist()) + (0.0,) \
            + orbit_state
        self.flow_command = self.scenario.transfer.rate
        self.control_torque = ZERO
        self.events = []  # (t, reason) each time the flow stopped at a limit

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
        return np.array(self._fuel0) + self.transferred * np.array(self._fuel_direction)

    @property
    def flow_rate(self):
        """Flow (kg/s) that runs now: the clamped command, or 0 at a reached limit."""
        return self.limits.applied(self.flow_command, self.transferred)

    @property
    def flow_stop_reason(self):
        """Why the commanded flow cannot run ('donor empty', ...), or None."""
        return self.limits.bound_reached(self.flow_command, self.transferred)

    def set_state(self, quaternion=None, omega=None, transferred=None):
        """Overwrite parts of the state: q_{eci<-stack} (4,), ω (3,) rad/s, x (kg)."""
        q = self.quaternion if quaternion is None else np.array(
            _finite_vector(quaternion, 'quaternion', 4))
        if not np.linalg.norm(q) > 0.0:
            raise InputError('quaternion must not be zero')
        w = self._state[4:7] if omega is None else _finite_vector(omega, 'angular velocity')
        x = self.transferred if transferred is None else float(transferred)
        if not self.limits.low <= x <= self.limits.high:
            raise InputError(f'transferred mass {x} kg outside [{self.limits.low}, '
                             f'{self.limits.high}] kg')
        self._state = tuple((q / np.linalg.norm(q)).tolist()) + tuple(w) + (x,) \
            + self._state[8:]

    # ----------------------------------------------------------------------------- inputs

    def set_flow_rate(self, rate):
        """Command a flow (kg/s); returns the clamped command. Non-finite raises InputError."""
        rate = float(rate)
        if not math.isfinite(rate):
            raise InputError(f'flow rate must be finite, got {rate}')
        self.flow_command = self.limits.clamp(rate)
        return self.flow_command

    def set_control_torque(self, torque):
        """Control torque (3,) N·m about the COM in stack axes, held until replaced."""
        self.control_torque = _finite_vector(torque, 'control torque')

    # ----------------------------------------------------------------------------- dynamics

    def _com(self, x):
        return tuple(c + x * s for c, s in zip(self._com0, self._com_shift))

    def _derivative(self, t, state, xdot):
        """d/dt of the full state (with an orbit): attitude, x, then r and v in eci."""
        x, r, v = state[7], state[8:11], state[11:14]
        inertia, inertia_dot, inverse = self._poly.at(x, xdot)
        q = _unit(state[:4])
        r_nb = quat_rows(q)
        forces, torques, _ = self.environment.evaluate(t, r, v, r_nb, _rows(inertia),
                                                       self._com(x))
        torque, force = self.control_torque, ZERO
        for name in torques:
            torque = tuple(a + b for a, b in zip(torque, torques[name]))
            force = tuple(a + b for a, b in zip(force, forces[name]))
        accel = gravity(r, j2=self.scenario.orbit.j2)
        f_eci = times_vector(r_nb, force)
        return rates(state, inertia, inertia_dot, inverse, torque) + (xdot,) + tuple(v) + \
            tuple(a + f / self.total_mass for a, f in zip(accel, f_eci))

    def _rk4(self, h, xdot):
        """One RK4 step of h seconds at a constant flow xdot."""
        if self.environment is None:
            self._state = rk4_step(self._state, h, xdot, self.control_torque, self._poly)
            return
        t, s = self.t, self._state
        k1 = self._derivative(t, s, xdot)
        k2 = self._derivative(t + 0.5 * h, _axpy(s, 0.5 * h, k1), xdot)
        k3 = self._derivative(t + 0.5 * h, _axpy(s, 0.5 * h, k2), xdot)
        k4 = self._derivative(t + h, _axpy(s, h, k3), xdot)
        new = tuple(y + h / 6.0 * (a + 2.0 * (b + c) + d)
                    for y, a, b, c, d in zip(s, k1, k2, k3, k4))
        self._state = _unit(new[:4]) + new[4:7] + (s[7] + h * xdot,) + new[8:]

    # ----------------------------------------------------------------------------- stepping

    def step(self, dt):
        """Advance dt seconds with one RK4 step (split at a flow-limit event)."""
        before = self.t, self._state
        t_end = self.t + dt
        remaining = dt
        try:
            while remaining > 1e-12 * dt:
                rate = self.flow_rate
                t_hit = self.limits.time_to_bound(rate, self.transferred)
                h = min(remaining, t_hit)
                self._rk4(h, rate)
                self.t += h
                remaining -= h
                if t_hit <= h:
                    self._stop_at_bound(rate, t_end - remaining)
            self.t = t_end
            problem = self._out_of_bounds(self._state)
        except ARITHMETIC as exc:
            problem = f'{type(exc).__name__} ({exc})'
        if problem:
            self.t, self._state = before  # keep the last good state
            self._stop(problem, before[0])

    def advance(self, duration, sample_period, rtol=1e-10, atol=1e-13):
        """Integrate adaptively (DOP853) for duration s and return the Trajectory sampled every
        sample_period s from the current time (both ends included)."""
        n = int(math.floor(duration / sample_period + 1e-9))
        times = self.t + sample_period * np.arange(n + 1)
        if times[-1] < self.t + duration - 1e-9:
            times = np.append(times, self.t + duration)
        samples = [], [], [], []
        while True:
            rate = self.flow_rate
            t_bound = self.t + self.limits.time_to_bound(rate, self.transferred)
            t_break = next((b for b in self._breaks if b > self.t), math.inf)
            seg_end = min(times[-1], t_bound, t_break)
            last = seg_end >= times[-1]
            mask = (times >= self.t) & ((times <= seg_end) if last else (times < seg_end))
            self._integrate(seg_end, rate, times[mask], rtol, atol, samples)
            if t_bound <= seg_end:
                self._stop_at_bound(rate, self.t)
            if last:
                break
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
        samples = [], [], [], []
        self._append(samples, self.t, self._state, self.flow_rate)
        for k in range(1, steps + 1):
            self.step(dt)
            if k % every == 0 or k == steps:
                self._append(samples, self.t, self._state, self.flow_rate)
        return self.trajectory(*samples)

    def _integrate(self, t_end, rate, t_eval, rtol, atol, samples):
        """DOP853 from self.t to t_end at a constant flow; appends samples at t_eval."""
        if t_end <= self.t:
            for _ in t_eval:
                self._append(samples, self.t, self._state, rate)
            return
        grid = np.append(t_eval[t_eval < t_end], t_end)  # t_end last, requested or not
        sol = solve_ivp(self._ivp_rhs, (self.t, t_end), np.array(self._state), method='DOP853',
                        t_eval=grid, rtol=rtol, atol=atol, args=(rate,))
        if not sol.success:
            raise RuntimeError(f'integration failed at t = {self.t:g} s: {sol.message}')
        for ti, y in zip(sol.t[:len(t_eval)], sol.y.T[:len(t_eval)]):
            self._append(samples, ti, y, rate)
        y_end = tuple(sol.y[:, -1].tolist())
        self._state = _unit(y_end[:4]) + y_end[4:]
        self.t = float(t_end)

    def _ivp_rhs(self, t, y, rate):
        state = tuple(y.tolist())
        try:
            if self.environment is not None:
                out = self._derivative(t, state, rate)
            else:
                inertia, inertia_dot, inverse = self._poly.at(state[7], rate)
                out = rates(state, inertia, inertia_dot, inverse, self.control_torque) + (rate,)
        except ARITHMETIC as exc:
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
            names = ['q_w', 'q_x', 'q_y', 'q_z', 'omega_x', 'omega_y', 'omega_z', 'transferred',
                     'r_x', 'r_y', 'r_z', 'v_x', 'v_y', 'v_z']
            bad = [n for n, v in zip(names, state) if not math.isfinite(v)]
            return f'{", ".join(bad[:3])} not finite'
        w = max(abs(state[4]), abs(state[5]), abs(state[6]))
        if w > OMEGA_LIMIT:
            return f'angular rate {w:.3g} rad/s beyond {OMEGA_LIMIT:g} rad/s'
        if len(state) > 8:
            r = math.sqrt(state[8] ** 2 + state[9] ** 2 + state[10] ** 2)
            if r < R_EARTH:
                return f'the orbit reached the ground (|r| = {r / 1e3:.1f} km)'
            if r > ORBIT_RADIUS_MAX:
                return f'the orbit left for deep space (|r| = {r:.3g} m)'
        return None

    def _stop(self, problem, t):
        raise SimulationError(
            f'the run stops after t = {t:.6g} s: {problem}. The scenario or the inputs are '
            'beyond what a spacecraft does (check masses against sizes, thrust, drag); '
            'nothing past this point is written')

    def _append(self, samples, t, y, rate):
        for store, value in zip(samples, (t, y, rate, self.control_torque)):
            store.append(value)

    def _stop_at_bound(self, rate, t):
        """The flow just reached its limit: set x exactly to it and log the event."""
        bound = self.limits.high if rate > 0.0 else self.limits.low
        self._state = self._state[:7] + (bound,) + self._state[8:]
        self.events.append((t, self.flow_stop_reason))

    # ----------------------------------------------------------------------------- outputs

    def sample(self):
        """The current state and every derived output (a Sample)."""
        return self._sample(self.t, self._state, self.flow_rate, self.control_torque)

    def trajectory(self, t, states, flows, controls):
        """Trajectory of sampled times (N,), states (N, 8|14), applied flows (N,), torques."""
        return Trajectory.from_samples([
            self._sample(float(ti), tuple(float(c) for c in y), float(r), tuple(u))
            for ti, y, r, u in zip(t, states, flows, controls)])

    def _sample(self, t, state, rate, control):
        """Outputs for one state; plain floats throughout (see rotation.py for why)."""
        q = _unit(state[:4])
        omega, x = state[4:7], state[7]
        i6, idot6, _ = self._poly.at(x, rate)
        inertia = _rows(i6)
        h_body = times_vector(inertia, omega)
        torques = {'mass_flow': tuple(-c for c in times_vector(_rows(idot6), omega)),
                   'control': tuple(control)}
        forces = {'mass_flow': ZERO, 'control': ZERO}
        r_nb = quat_rows(q)
        shadow = False
        if self.environment is not None:
            position, velocity = tuple(state[8:11]), tuple(state[11:14])
            env_forces, env_torques, shadow = self.environment.evaluate(
                t, position, velocity, r_nb, inertia, self._com(x))
            torques.update(env_torques)
            forces.update(env_forces)
            r_frame = transpose_times(lvlh_rows(position, velocity), r_nb)
        else:
            position = velocity = ZERO
            r_frame = r_nb
        torques['total'] = tuple(sum(parts) for parts in zip(*torques.values()))
        forces['total'] = tuple(sum(parts) for parts in zip(*forces.values()))
        return Sample(
            t=t, quaternion=q, omega=tuple(omega), euler_321=euler321_of_rows(r_frame),
            mass=self.total_mass, com=self._com(x), inertia=inertia,
            fuel=tuple(f + x * d for f, d in zip(self._fuel0, self._fuel_direction)),
            flow_rate=rate, transferred=x, torques=torques, forces=forces,
            angular_momentum=times_vector(r_nb, h_body),
            rotational_energy=0.5 * sum(w * h for w, h in zip(omega, h_body)),
            position=position, velocity=velocity, in_shadow=float(shadow),
            tank_names=self.tank_names,
            euler_frame='lvlh' if self.environment is not None else 'eci')


def _rows(s):
    """6-tuple (xx, yy, zz, xy, xz, yz) -> 3×3 rows."""
    return ((s[0], s[3], s[4]), (s[3], s[1], s[5]), (s[4], s[5], s[2]))


def _unit(q):
    n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) ** 0.5
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def _axpy(y, a, k):
    return tuple(yi + a * ki for yi, ki in zip(y, k))
