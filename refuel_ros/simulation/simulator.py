"""The Simulator: the composition of one docked stack, its state and its inputs; no ROS here.

It builds the stack's parts from a scenario (the rigid hub of the mass model, the state parts
in dynamics/ and actuators/, the environment), holds the state and the inputs, and hands the
work to one module per concern:

* simulation/rhs.py: the right-hand side (the rigid, gyrostat and coupled equations);
* simulation/fixed_step.py: ``step(dt)``, one RK4 step (what sim_node does each tick);
* simulation/adaptive.py: ``advance(duration, ...)``, DOP853 with event location (offline);
* simulation/impulses.py, events.py, thrusting.py: jumps of ṁ, flow stops, thruster switches;
* simulation/bounds.py: when a state is no spacecraft's;
* simulation/sampling.py: the output record (Sample) and what the sensors sense.

Inputs: a flow-rate command (kg/s, donor -> receiver, clamped to the scenario's limits;
dynamics/flow.py schedules it) and a control torque (N·m about the COM, stack axes, held
constant between commands). State: (q, ω, x) without an orbit; (q, ω, x, r, v) with one, r and
v the COM position and velocity in eci; then the parts' states (burned propellant, slosh,
wheels). Both integrators stop the flow exactly when a tank limit or the scenario's amount is
reached (PHYSICS.md §2 check 12).
"""
import math

import numpy as np

from ..actuators.thrusters import Thrusters
from ..actuators.wheels import ReactionWheels
from ..dynamics.eom import InertiaPolynomial
from ..dynamics.flow import FlowSchedule
from ..dynamics.hinged_panels import HingedPanels
from ..dynamics.line import TransferLine
from ..dynamics.mass import TransferInertia
from ..dynamics.parts import Coupling
from ..dynamics.rotation import euler321_to_matrix, matrix_to_quat
from ..dynamics.slosh import Slosh
from ..dynamics.stack import (
    FlowLimits, hinged_panels, mass_model, slosh_labels, slosh_masses, transfer_path)
from ..dynamics.vec import ZERO, cross
from ..environment.model import Environment
from ..environment.orbit import elements_to_state, lvlh_to_eci
from ..errors import InputError
from . import adaptive, fixed_step, impulses, sampling, thrusting
from .adaptive import ATOL, RTOL
from .bounds import SLOSH_LIMIT, finite_vector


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
        self.flow = FlowSchedule(self.limits, scenario.transfer.ramp_s)
        self.parts = self.build_parts(fuel0, direction, (donor, receiver))
        self._coupling = Coupling(self.parts)
        self._switching = (thrusting,) if self.rcs else ()  # parts with switches in time
        self._fast = not self.parts  # the thesis's rigid equations
        self._gyrostat = self._coupling.rotors
        self._orbit_size = 6 if scenario.orbit else 0
        self._eff = 8 + self._orbit_size  # where the parts' states start
        self.slosh_labels = self.slosh.names if self.slosh else ()
        self._breaks = sorted({t for th in scenario.thrusters for w in th.schedule for t in w})
        self.reset()

    def build_parts(self, fuel0, direction, flowing):
        """The state parts the scenario has (dynamics/parts.py), in the order of their
        states; a new part is one more line here. The thrusters come first: the others'
        terms need the COM of what the burn leaves."""
        scenario, model = self.scenario, self.model
        self.rcs = Thrusters(scenario.rcs, list(self.tank_names), model.tank_position,
                             model.tank_unit_inertia, flowing) if scenario.rcs else None
        masses = slosh_masses(scenario)
        self.slosh = Slosh(masses, fuel0, direction, model.tank_position,
                           model.tank_unit_inertia, flowing, self._shift,
                           slosh_labels(scenario), self.tank_names) if masses else None
        hinged = hinged_panels(scenario)
        # after slosh: its adjust builds İ afresh, the panels' adds to it
        self.panels = HingedPanels(*hinged) if hinged[0] else None
        self.panel_names = self.panels.names if self.panels else ()
        self.line = TransferLine(transfer_path(scenario))
        moving = scenario.rcs or self.panels  # a burn or a panel moves the COM off the line
        if not (any(self.line.lever(self._com0)) or any(cross(self._com_shift, self.line.span))
                or moving):
            self.line = None  # h_rel ≡ 0 at every fill: the thesis's equations bit for bit
        self.wheels = ReactionWheels(scenario.wheels) if scenario.wheels else None
        self.wheel_names = self.wheels.names if self.wheels else ()
        self.rcs_names = self.rcs.names if self.rcs else ()
        return tuple(p for p in (self.rcs, self.slosh, self.panels, self.line, self.wheels)
                     if p)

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
        for part in self.parts:
            part.reset()
        self._state = tuple(matrix_to_quat(r_nb).tolist()) + tuple(omega.tolist()) + (0.0,) \
            + orbit_state + effector_state
        self.flow.reset(self.scenario.transfer.rate)
        self.control_torque = ZERO
        self.events = []  # (t, reason) each time the flow stopped at a limit
        self.rcs_events = []  # (t, 'thruster tank rcs empty')
        self._offs = []  # (t, thruster index): when the firing thrusters stop
        self.firings = 0  # thruster firings commanded (one per thruster and command)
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
        for k, b in self._coupling.drawn(state[self._eff:]):
            fuel[k] -= b
        return tuple(fuel)

    @property
    def mass(self):
        """Total mass now (kg): less than at t = 0 by the propellant the thrusters burned."""
        return self.total_mass - sum(b for _, b in self._coupling.drawn(self._state[self._eff:]))

    def part_state(self, part, state=None):
        """part's slice of state (the current one by default); () for an absent part."""
        if part is None:
            return ()
        start, stop = self._coupling.span(part)
        return (self._state if state is None else state)[self._eff + start:self._eff + stop]

    @property
    def flow_rate(self):
        """Flow (kg/s) that runs now: the clamped (ramped) command, or 0 at a reached limit."""
        return self.flow.segment(self.t, self.transferred)[0]

    @property
    def flow_command(self):
        """The flow commanded (kg/s, clamped to the limits; the ramp moves toward it)."""
        return self.flow.command

    @property
    def ramp_s(self):
        return self.flow.ramp_s

    @property
    def flow_stop_reason(self):
        """Why the commanded flow cannot run ('donor empty', ...), or None."""
        return self.limits.bound_reached(self.flow_command, self.transferred)

    @property
    def slosh_state(self):
        """Slosh displacements (m) then rates (m/s), in the order of ``slosh_labels``."""
        return np.array(self.part_state(self.slosh))

    @property
    def wheel_speeds(self):
        """Wheel speeds relative to the body (rad/s), in the order of ``wheel_names``."""
        return np.array(self.part_state(self.wheels)[:len(self.wheel_names)])

    @property
    def wheel_angles(self):
        """Rotor angles (rad, relative to the body, unwrapped) since t = 0."""
        return np.array(self.part_state(self.wheels)[len(self.wheel_names):])

    def set_state(self, quaternion=None, omega=None, transferred=None, slosh=None,
                  wheel_speeds=None):
        """Overwrite parts of the state: q_{eci<-stack} (4,), ω (3,) rad/s, x (kg), slosh
        displacements then rates (m, m/s) in the order of ``slosh_labels``, wheel speeds
        (rad/s) in the order of ``wheel_names``."""
        q = self.quaternion if quaternion is None else np.array(
            finite_vector(quaternion, 'quaternion', 4))
        if not np.linalg.norm(q) > 0.0:
            raise InputError('quaternion must not be zero')
        w = self._state[4:7] if omega is None else finite_vector(omega, 'angular velocity')
        x = self.transferred if transferred is None else float(transferred)
        if not self.limits.low <= x <= self.limits.high:
            raise InputError(f'transferred mass {x} kg outside [{self.limits.low}, '
                             f'{self.limits.high}] kg')
        parts = self._state[self._eff:]
        if slosh is not None:
            values = finite_vector(slosh, 'slosh state', len(self.slosh_labels))
            problem = self.slosh.problem(values)
            if problem or max(map(abs, values), default=0.0) > SLOSH_LIMIT:
                raise InputError(f'slosh state {list(values)}: {problem or "too fast"}')
            parts = self._replaced(parts, self.slosh, values)
        if wheel_speeds is not None:
            speeds = finite_vector(wheel_speeds, 'wheel speeds', len(self.wheel_names))
            for spec, v in zip(self.scenario.wheels, speeds):
                if abs(v) > spec.max_speed:
                    raise InputError(f'wheel {spec.name!r} speed {v:g} rad/s beyond its '
                                     f'max_speed {spec.max_speed:g} rad/s')
            parts = self._replaced(parts, self.wheels, speeds)
        self._state = tuple((q / np.linalg.norm(q)).tolist()) + tuple(w) + (x,) \
            + self._state[8:self._eff] + tuple(parts)

    def _replaced(self, parts, part, values):
        """The parts' states with part's first len(values) states set to values."""
        start, _ = self._coupling.span(part)
        return parts[:start] + tuple(values) + parts[start + len(values):]

    # ----------------------------------------------------------------------------- inputs

    def set_flow_rate(self, rate):
        """Command a flow (kg/s); returns the clamped command. Non-finite raises InputError.

        With ``transfer.ramp_s`` the applied flow moves linearly to it over ramp_s seconds;
        without, it steps, and the line's momentum jump is applied as an impulse."""
        rate = float(rate)
        if not math.isfinite(rate):
            raise InputError(f'flow rate must be finite, got {rate}')
        before = self.flow_rate
        self.flow.set(self.t, self.limits.clamp(rate))
        impulses.jump(self, self.flow_rate - before)
        return self.flow.command

    def set_control_torque(self, torque):
        """Control torque (3,) N·m about the COM in stack axes, held until replaced."""
        self.control_torque = finite_vector(torque, 'control torque')

    def set_wheel_torques(self, torques):
        """Motor torques (N·m) per wheel in the order of ``wheel_names``, held until replaced;
        returns them clamped to each wheel's max_torque."""
        if self.wheels is None:
            raise InputError('this scenario has no reaction wheels (actuators.reaction_wheels)')
        return self.wheels.command(finite_vector(torques, 'wheel torques',
                                                 len(self.wheel_names)))

    def fire(self, on_times):
        """Fire the RCS thrusters (``rcs_names`` order) from now for on_times s each (0: not);
        returns the on-times applied (simulation/thrusting.py)."""
        return thrusting.fire(self, on_times)

    @property
    def firing_plan(self):
        """[(thruster index, sim time its firing ends)] of the thrusters firing now."""
        return thrusting.firing_plan(self)

    def thruster_torques(self):
        """Each RCS thruster's torque when it fires (N·m about the COM now, stack axes)."""
        return thrusting.thruster_torques(self)

    # ----------------------------------------------------------------------------- the flow

    # ----------------------------------------------------------------------------- dynamics

    # ----------------------------------------------------------------------------- stepping

    def step(self, dt):
        """Advance dt seconds with one RK4 step (split at flow-limit events and ramp ends).
        Successive steps of one dt land exactly on base + k·dt (simulation/fixed_step.py)."""
        fixed_step.step(self, dt)

    def advance(self, duration, sample_period, rtol=RTOL, atol=ATOL, progress=None):
        """Integrate adaptively (DOP853) for duration s and return the Trajectory sampled every
        sample_period s from the current time, both ends included (None: unsampled, returns
        None); progress(done, total): told the samples passed (simulation/adaptive.py)."""
        return adaptive.advance(self, duration, sample_period, rtol, atol, progress)

    def run_fixed(self, duration, dt, sample_period):
        """Fixed-step RK4 for duration s; Trajectory sampled every sample_period s (a multiple
        of dt), both ends included."""
        return fixed_step.run_fixed(self, duration, dt, sample_period)

    # ----------------------------------------------------------------------------- outputs

    def sensor_truth(self, point=ZERO, sample=None):
        """What sensors sense now (sensors.suite.Truth) at point (m, stack coordinates):
        simulation/sampling.py."""
        return sampling.sensor_truth(self, point, sample)

    def sample(self):
        """The current state and every derived output (a Sample)."""
        return sampling.sample(self)

    def _sample(self, t, state, rate, control):
        """Outputs for one state (simulation/sampling.py; a batch passes arrays)."""
        return sampling.sample_of(self, t, state, rate, control)

    def trajectory(self, t, states, flows, controls, modes=None):
        """Trajectory of sampled times (N,), states, applied flows (N,), torques and the
        parts' modes (which thrusters fired) at each sample."""
        return sampling.trajectory(self, t, states, flows, controls, modes)
