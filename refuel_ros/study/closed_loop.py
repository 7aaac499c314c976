"""The closed loop of ``runs.run_loop`` for many runs at once (issue 20): the example
controller with the ideal torque actuator on the true state, at fixed RK4 steps or
adaptively, each run bit for bit its run alone.

Every control period, as run_loop does for one run: the samples that are due are kept, the PD
law (control/pd.py) turns every run's attitude and rate into a torque, saturated by the
command rules (commands.saturate) and held over the period, the effort adds the period
(control/effort.py), and the runs take the period's steps together
(simulation/batched_fixed.py; adaptively, each its own DOP853 solve of the period,
simulation/batched.py). The law, the saturation and the effort are the single run's
own functions on (N,) arrays; a run ends at its own last period and leaves the batch, and
once few are left each goes on alone (``OneRun``, the same functions on floats).
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..commands import saturate
from ..control.effort import Effort
from ..control.pd import PdLaw
from ..errors import SimulationError
from ..runs import Run, loop_grid
from ..simulation import sampling
from ..simulation.adaptive import RTOL
from ..simulation.batched import AdaptiveBatch, BatchFailed
from ..simulation.batched_fixed import FixedBatch
from ..simulation.dop853 import StepTooSmall
from ..simulation.state import unit


def unbatchable_loop(loop):
    """Why a closed loop with these settings cannot be batched (a phrase), or None."""
    if loop.get('actuator') != 'torque' or loop.get('feedback') != 'truth':
        return 'a loop other than ideal torque on the true state'
    return None


LIVE_MIN = 8  # fewer live runs go on one at a time: numpy's per-call cost makes a batch of
# a few slower than the same runs alone (a long run left alone in a batch: 4 to 11 times)


@dataclass
class _Loop:
    """What every period of a batch's loop reads: the settings and the runs' records."""

    sims: list
    grid: object
    ends: np.ndarray  # each run's last period
    limit: float
    step: float
    rtol: float
    snaps: list = field(default_factory=list)  # (k, runs, t, states, flows, controls)
    figures: list = None  # each run's effort at its end
    live_min: int = LIVE_MIN


def run_loops(sims, durations, rate_hz, step, loop, rtol=RTOL, live_min=LIVE_MIN):
    """[runs.Run] of run_loop on every Simulator of sims (unbatchable() None, stackable
    together) for its duration, with the controller settings loop, at fixed steps or (step
    None) adaptively; once fewer than live_min runs are left, each goes on alone.
    BatchFailed if a run leaves the bounds (the sims are then spent: build them again to
    run alone)."""
    grids = [loop_grid(d, rate_hz, step, loop['control_hz']) for d in durations]
    ctx = _Loop(list(sims), grids[0], np.array([g.steps for g in grids]),
                loop.get('max_control_torque', math.inf), step, rtol,
                figures=[0.0] * len(sims), live_min=live_min)
    batch = FixedBatch(sims) if step else AdaptiveBatch(sims, rtol)
    _drive(ctx, batch, PdLaw(loop['kp'], loop['kd']), Effort(), np.arange(len(sims)), 0)
    return [Run(_trajectory(sim, ctx.snaps, run, ctx.ends[run], ctx.grid.every), [],
                _effort(value)) for run, (sim, value) in enumerate(zip(sims, ctx.figures))]


def _drive(ctx, batch, law, effort, index, k, sampled=False):
    """The loop of the runs index (column j: run index[j]) from period k (its samples taken
    already if sampled) to their ends."""
    while True:
        done = ctx.ends[index] == k
        if (k % ctx.grid.every == 0 or done.any()) and not sampled:  # all runs at once
            ctx.snaps.append((k, index) + batch.snapshot())
        sampled = False
        for j in np.flatnonzero(done):
            ctx.figures[index[j]] = _element(effort.torque_integral, j)
            batch.finish(j)
        if done.all():
            return
        if done.any():  # the ended runs leave
            keep = np.flatnonzero(~done)
            index, batch = index[keep], batch.take(keep)
            law.target = tuple(c[keep] for c in law.target)
            effort.torque_integral = effort.torque_integral[keep]
        if len(index) < ctx.live_min and not isinstance(batch, OneRun):
            for j, run in enumerate(index):  # each on alone, where it is
                batch.finish(j)
                one = PdLaw(law.kp, law.kd, None)
                if law.target is not None:  # None: no period taken yet (too few from start)
                    one.target = tuple(float(c[j]) for c in law.target)
                alone = Effort()
                alone.torque_integral = _element(effort.torque_integral, j)
                _drive(ctx, OneRun(ctx.sims[run], ctx.rtol), one, alone, index[j:j + 1], k,
                       sampled=True)
            return
        state = batch.state  # (an adaptive batch builds it from its Simulators)
        torque = law.torque(unit(state[:4]), state[4:7])
        if torque is None:
            raise BatchFailed('a state the controller cannot use')
        batch.set_control(saturate(torque, ctx.limit))
        effort.add_step(batch, ctx.grid.period)
        for _ in range(ctx.grid.substeps):
            batch.step(ctx.step)
        if not ctx.step:
            batch.advance(ctx.grid.period)
        k += 1


def _element(value, j):
    """Column j of a figure that is a float (one run, or nothing added yet) or an array."""
    return float(value if np.ndim(value) == 0 else value[j])


class OneRun:
    """One Simulator with the batches' face, on floats: a run that goes on alone computes
    exactly what run_loop computes for it (the same functions, on numbers)."""

    wheels = rcs = None

    def __init__(self, sim, rtol):
        self.sim, self.rtol = sim, rtol

    @property
    def state(self):
        return self.sim._state

    @property
    def control_torque(self):
        return self.sim.control_torque

    def set_control(self, torque):
        self.sim.control_torque = tuple(float(c) for c in torque)

    def step(self, dt):
        try:
            self.sim.step(dt)
        except SimulationError as exc:
            raise BatchFailed(str(exc)) from None

    def advance(self, duration):
        try:
            self.sim.advance(duration, None, rtol=self.rtol)
        except (SimulationError, StepTooSmall) as exc:
            raise BatchFailed(str(exc)) from None

    def finish(self, j):
        pass

    def snapshot(self):
        sim = self.sim
        return (sim.t, np.array(sim._state)[:, None], np.array([sim.flow_rate]),
                np.array(sim.control_torque)[:, None])


def _trajectory(sim, snaps, run, end, every):
    """Run run's Trajectory from the snapshots: its samples as run_loop keeps them."""
    t, states, flows, controls = [], [], [], []
    for k, index, time, state, flow, control in snaps:
        j = np.searchsorted(index, run)
        if k > end or j == len(index) or index[j] != run or (k % every and k != end):
            continue
        t.append(time)
        states.append(state[:, j])
        flows.append(flow[j])
        controls.append(tuple(control[:, j].tolist()))
    return sampling.trajectory(sim, t, states, flows, controls)


def _effort(torque_integral):
    effort = Effort()
    effort.torque_integral = torque_integral
    return effort
