"""What the control cost: the figures of issue 11, for sim_node's /diagnostics and for offline
runs alike.

Accumulated step by step with the commands held over each step (the zero-order hold the
controller commands), from the values applied at the step's start:

* torque_integral_nms   ∫ |τ_c| dt, τ_c the control torque on the structure: the ideal
                        actuator's torque plus the wheels' reaction −Σ u_i e_i (N·m·s)
* peak_wheel_momentum   max |Σ J_i Ω_i e_i|, the wheels' stored momentum (N·m·s)
* wheel_energy_j        ∫ Σ |u_i Ω_i| dt, the motors' mechanical work without regeneration (J)
"""
import math


class Effort:
    """Running control-effort figures of one run of a Simulator."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.torque_integral = 0.0
        self.peak_wheel_momentum = 0.0
        self.wheel_energy = 0.0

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
        self.torque_integral += math.sqrt(tx * tx + ty * ty + tz * tz) * dt

    def values(self, wheels=False):
        """{name: value} for tables and /diagnostics."""
        out = {'torque_integral_nms': self.torque_integral}
        if wheels:
            out['peak_wheel_momentum_nms'] = self.peak_wheel_momentum
            out['wheel_energy_j'] = self.wheel_energy
        return out
