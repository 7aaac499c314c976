"""Many fixed-step runs at once (issue 20): sim_node's RK4 step for N runs without parts,
each bit for bit its run alone.

A step of the batch is ``fixed_step.rk4`` itself on a Stack (simulation/batched.py: the runs
seen as one Simulator whose numbers are (N,) arrays), so the batch has no equations of its
own. Every run lands on the same grid t = base + k·dt, as each does alone. A run whose flow
reaches its tank limit inside a step is the exception: that step is split at the limit
(fixed_step.step), so the run takes it alone, on its own Simulator, and the others take
theirs whole; neither waits for the other or moves off its grid.
"""
import numpy as np

from ..errors import SimulationError
from . import fixed_step
from .batched import BatchFailed, Stack, check


class FixedBatch:
    """The runs of Simulators sims (each unbatchable() None, stackable together, all at
    one time) stepped together; ``state`` holds run j in column j."""

    def __init__(self, sims):
        self.sims = list(sims)
        self.t = sims[0].t
        if any(s.t != self.t for s in sims):
            raise ValueError('the runs of a batch start at one time')
        self.stack = Stack(self.sims)
        self.stack._state = tuple(np.array(c, dtype=float) for c in
                                  zip(*(s._state for s in self.sims)))
        self.command = np.array([s.flow.ramp[2] for s in self.sims])  # no ramps in a batch
        self.high = np.array([s.limits.high for s in self.sims])
        self.low = np.array([s.limits.low for s in self.sims])
        self._clock = (self.t, None, 0)

    wheels = rcs = None  # a closed loop's effort (control/effort.py) asks

    @property
    def state(self):
        return self.stack._state

    @property
    def control_torque(self):
        return self.stack.control_torque

    @property
    def size(self):
        return len(self.sims)

    def state_of(self, j):
        """Run j's state as its Simulator holds it (a tuple of floats)."""
        return tuple(float(c[j]) for c in self.stack._state)

    def set_control(self, torque):
        """The control torque (N·m, stack axes) each run holds: a 3-tuple of (N,) arrays."""
        self.stack.control_torque = tuple(np.asarray(c, dtype=float) for c in torque)

    def step(self, dt):
        """Every run one step of dt s, as ``Simulator.step(dt)`` each; BatchFailed where a
        run alone would stop (then run them alone: each stops with its own message)."""
        base, step_dt, k = self._clock
        if step_dt != dt:
            base, step_dt, k = self.t, dt, 0
        t_end = base + (k + 1) * dt
        h = t_end - self.t
        rate = self.rate
        alone = np.flatnonzero(self._time_to_bound(rate) <= h)  # a flow stop inside the step
        for j in alone:
            self.finish(j)  # its Simulator at the step's start
        stack = self.stack
        with np.errstate(all='ignore'):
            stack.t = np.full(self.size, self.t)
            fixed_step.rk4(stack, h, (stack.t, rate, 0.0))
        for j in alone:
            self._alone(j, dt)
        self.t, self._clock = t_end, (base, step_dt, k + 1)
        check(np.array(self.stack._state).T)

    @property
    def rate(self):
        """Each run's flow now (kg/s), FlowSchedule.segment's without a ramp: the command,
        or 0 once x is at the limit it flows toward."""
        x = self.stack._state[7]
        stopped = ((self.command > 0.0) & (x >= self.high)) \
            | ((self.command < 0.0) & (x <= self.low))
        return np.where(stopped, 0.0, self.command)

    def _time_to_bound(self, rate):
        """FlowLimits.time_to_bound of every run at constant flow (a batch has no ramps),
        the same divisions on arrays: inf where nothing flows."""
        x = self.stack._state[7]
        with np.errstate(divide='ignore', invalid='ignore'):
            return np.where(rate > 0.0, (self.high - x) / rate,
                            np.where(rate < 0.0, (self.low - x) / rate, np.inf))

    def _alone(self, j, dt):
        """Run j's step on its own Simulator (split at its flow stop), put back in column j."""
        sim = self.sims[j]
        try:
            sim.step(dt)
        except SimulationError as exc:
            raise BatchFailed(str(exc)) from None
        for column, value in zip(self.stack._state, sim._state):
            column[j] = value  # its command holds: a stop leaves x at the bound, rate() 0

    def take(self, keep):
        """A batch of the runs at indices keep only (the others ended), in that order."""
        out = FixedBatch.__new__(FixedBatch)
        out.sims = [self.sims[j] for j in keep]
        out.t, out._clock = self.t, self._clock
        out.stack = Stack(out.sims)
        out.stack._state = tuple(c[keep] for c in self.stack._state)
        out.stack.control_torque = tuple(c[keep] for c in self.stack.control_torque)
        out.command, out.high, out.low = self.command[keep], self.high[keep], self.low[keep]
        return out

    def snapshot(self):
        """(t, states (n, N), flows (N,), control torques (3, N)) now, copied."""
        return (self.t, np.array(self.stack._state), self.rate,
                np.array(self.stack.control_torque))

    def finish(self, j):
        """Leave run j's Simulator where the run is now (its time, state and clock)."""
        sim = self.sims[j]
        sim.t, sim._clock, sim._state = self.t, self._clock, self.state_of(j)
        sim.control_torque = tuple(float(c[j]) for c in self.stack.control_torque)
