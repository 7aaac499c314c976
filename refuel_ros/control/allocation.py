"""Torque allocation to reaction wheels, with momentum management in the null space.

A motor torque u_i on rotor i acts on the structure as −u_i e_i, so the body torque of the
commands u (n,) is τ = −A u with A = [e_1 … e_n] (3, n). The allocation

    u = −A⁺ τ_cmd − k_null · N (h_w − h_target),    N = I − A⁺ A,  h_w = J Ω (per wheel)

gives τ_cmd exactly (N is the null space of A: those torques move momentum between the wheels
and leave the stack alone) and drives the wheels' momentum toward h_target there (by default
the least-momentum distribution, h_target = 0). With four wheels in a pyramid the null space
is one direction, which keeps the wheels from bunching toward saturation. Within the limits
the management takes only the room the torque leaves; a torque beyond a wheel's max_torque
is scaled down as a whole (its direction kept) and the management waits. Dumping the
stack's own momentum needs an external torque (thrusters), not wheels.
"""
import math

import numpy as np


class WheelAllocator:
    """Allocation for the scenario's wheels (scenario.Wheel specs)."""

    def __init__(self, wheels, k_null=0.1, h_target=None):
        self.names = tuple(w.name for w in wheels)
        self.axes = np.array([w.axis for w in wheels], dtype=float).T  # (3, n)
        if np.linalg.matrix_rank(self.axes) < 3:
            raise ValueError('the wheel axes do not span three dimensions: they cannot give '
                             'an arbitrary torque')
        self.pinv = np.linalg.pinv(self.axes)
        self.null = np.eye(len(self.names)) - self.pinv @ self.axes
        self.inertia = np.array([w.inertia for w in wheels], dtype=float)
        self.max_torque = np.array([w.max_torque for w in wheels], dtype=float)
        self.k_null = float(k_null)
        self.h_target = np.zeros(len(self.names)) if h_target is None else np.asarray(h_target)

    def motor_torques(self, torque, speeds):
        """Motor torques (N·m, per wheel) for the body torque τ (N·m, stack axes) at wheel
        speeds (rad/s, relative to the body)."""
        u = -self.pinv @ np.asarray(torque, dtype=float)
        over = np.max(np.abs(u) / self.max_torque)
        if over >= 1.0:  # no room left: the torque, scaled down, and no management
            return np.clip(u / over, -self.max_torque, self.max_torque)  # round-off
        extra = -self.k_null * self.null @ (self.inertia * np.asarray(speeds) - self.h_target)
        # as much of the management as fits within every wheel's limit
        room = [(m - math.copysign(1.0, e) * t) / abs(e)
                for t, e, m in zip(u, extra, self.max_torque) if e != 0.0]
        u = u + min([1.0] + room) * extra
        return np.clip(u, -self.max_torque, self.max_torque)  # round-off, not a saturation

    def body_torque(self, motor_torques):
        """τ = −A u (N·m, stack axes) of motor torques u."""
        return -self.axes @ np.asarray(motor_torques, dtype=float)


class ThrusterAllocator:
    """Torque allocation to on/off thrusters by pulse-width modulation.

    Over a control period Δ, thruster j fired for t_j delivers the angular impulse b_j t_j,
    b_j = (p_j − c) × F_j its torque about the COM c. The on-times solve the bounded least
    squares min |B t − τ Δ| with 0 ≤ t_j ≤ Δ (scipy's lsq_linear), so opposed thrusters are
    not fired against each other; an on-time below the thruster's min_on_s is not fired (the
    minimum impulse bit), which leaves a dead band around zero torque.
    """

    def __init__(self, thrusters, com):
        self.names = tuple(t.name for t in thrusters)
        self.min_on = np.array([t.min_on_s for t in thrusters], dtype=float)
        c = np.asarray(com, dtype=float)
        self.columns = np.array([np.cross(np.asarray(t.position) - c,
                                          -t.thrust * np.asarray(t.direction))
                                 for t in thrusters]).T  # (3, n) N·m per thruster
        if np.linalg.matrix_rank(self.columns) < 3:
            raise ValueError('the thrusters\' torques do not span three dimensions')

    def on_times(self, torque, period):
        """On-times (s, per thruster) over a period (s) for the torque (N·m, stack axes)."""
        from scipy.optimize import lsq_linear
        target = np.asarray(torque, dtype=float) * period
        if not np.any(target):
            return np.zeros(len(self.names))
        t = lsq_linear(self.columns, target, bounds=(0.0, period), method='bvls').x
        t = np.clip(t, 0.0, period)
        t[t < np.maximum(self.min_on, 1e-9 * period)] = 0.0
        return t
