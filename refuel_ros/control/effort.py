"""What the control cost: the figures of issue 11, for sim_node's /diagnostics and for offline
runs alike.

Accumulated step by step with the commands held over each step (the zero-order hold the
controller commands), from the values applied at the step's start:

* torque_integral_nms   ∫ |τ_c| dt, τ_c the control torque on the structure: the ideal
                        actuator's torque, the wheels' reaction −Σ u_i e_i and the torque of
                        the thrusters while they fire (N·m·s; exact over a step's pulses, with
                        the lever arms of its start)
* peak_wheel_momentum   max |Σ J_i Ω_i e_i|, the wheels' stored momentum (N·m·s)
* wheel_energy_j        ∫ Σ |u_i Ω_i| dt, the motors' mechanical work without regeneration (J)
* propellant_kg         the propellant the thrusters burned (the Simulator's own account)
* firings               thruster firings (one per thruster and step it fires in)
"""
import math

from ..dynamics.generic import sqrt


class Effort:
    """Running control-effort figures of one run of a Simulator."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.torque_integral = 0.0
        self.peak_wheel_momentum = 0.0
        self.wheel_energy = 0.0
        self._sim = None  # the Simulator whose burn is counted (it keeps the account)

    def add_step(self, sim, dt):
        """Account for the step of dt s that starts now, with sim's held commands."""
        tx, ty, tz = sim.control_torque
        if sim.wheels is not None:
            speeds = sim.wheel_speeds
            applied = sim.wheels.applied(speeds)
            hx = hy = hz = 0.0
            for spec, u, s in zip(sim.scenario.wheels, applied, speeds):
                ex, ey, ez = spec.axis
                tx, ty, tz = tx - u * ex, ty - u * ey, tz - u * ez
                j = spec.inertia * s
                hx, hy, hz = hx + j * ex, hy + j * ey, hz + j * ez
                self.wheel_energy += abs(u * s) * dt
            self.peak_wheel_momentum = max(self.peak_wheel_momentum,
                                           math.sqrt(hx * hx + hy * hy + hz * hz))
        pulses = []  # (end s from now, torque) of the thrusters firing over this step
        if sim.rcs is not None:
            arms = sim.thruster_torques()
            pulses = sorted((min(t - sim.t, dt), arms[j]) for j, t in sim.firing_plan)
            self._sim = sim
        start = 0.0
        for i in range(len(pulses) + 1):
            end = pulses[i][0] if i < len(pulses) else dt
            x = tx + sum(p[1][0] for p in pulses[i:])
            y = ty + sum(p[1][1] for p in pulses[i:])
            z = tz + sum(p[1][2] for p in pulses[i:])
            self.torque_integral += sqrt(x * x + y * y + z * z) * max(0.0, end - start)
            start = max(start, end)

    def values(self, wheels=False, thrusters=False):
        """{name: value} for tables and /diagnostics."""
        out = {'torque_integral_nms': self.torque_integral}
        if wheels:
            out['peak_wheel_momentum_nms'] = self.peak_wheel_momentum
            out['wheel_energy_j'] = self.wheel_energy
        if thrusters:
            sim = self._sim
            out['propellant_kg'] = sim.total_mass - sim.mass if sim is not None else 0.0
            out['firings'] = sim.firings if sim is not None else 0
        return out
