"""The closed loop of ``runs.run_loop`` for many runs at once (issue 20): the example
controller with the ideal torque actuator on the true state, at fixed RK4 steps or
adaptively, each run bit for bit its run alone.

Every control period, as run_loop does for one run: the samples that are due are kept, the PD
law (control/pd.py) turns every run's attitude and rate into a torque, saturated by the
command rules (commands.saturate) and held over the period, the effort adds the period
(control/effort.py), and the runs take the period's steps together
(simulation/batched_fixed.py; adaptively, each its own DOP853 solve of the period,
simulation/batched.py). The law, the saturation and the effort are the single run's
own functions on (N,) arrays; a run ends at its own last period and leaves the batch.
"""
import math

import numpy as np

from ..commands import saturate
from ..control.effort import Effort
from ..control.pd import PdLaw
from ..runs import Run, loop_grid
from ..simulation import sampling
from ..simulation.adaptive import RTOL
from ..simulation.batched import AdaptiveBatch, BatchFailed
from ..simulation.batched_fixed import FixedBatch
from ..simulation.state import unit


def unbatchable_loop(loop):
    """Why a closed loop with these settings cannot be batched (a phrase), or None."""
    if loop.get('actuator') != 'torque' or loop.get('feedback') != 'truth':
        return 'a loop other than ideal torque on the true state'
    return None


def run_loops(sims, durations, rate_hz, step, loop, rtol=RTOL):
    """[runs.Run] of run_loop on every Simulator of sims (unbatchable() None, stackable
    together) for its duration, with the controller settings loop, at fixed steps or (step
    None) adaptively; BatchFailed if a run leaves the bounds (the sims are then spent:
    build them again to run alone)."""
    grids = [loop_grid(d, rate_hz, step, loop['control_hz']) for d in durations]
    grid, ends = grids[0], np.array([g.steps for g in grids])
    batch = FixedBatch(sims) if step else AdaptiveBatch(sims, rtol)
    law, effort = PdLaw(loop['kp'], loop['kd']), Effort()
    limit = loop.get('max_control_torque', math.inf)
    index = np.arange(len(sims))  # the run in each column
    snaps, figures = [], [0.0] * len(sims)
    for k in range(int(ends.max()) + 1):
        done = ends[index] == k
        if k % grid.every == 0 or done.any():  # run_loop's samples, all runs at once
            snaps.append((k, index) + batch.snapshot())
        for j in np.flatnonzero(done):
            figures[index[j]] = float(np.broadcast_to(effort.torque_integral, done.shape)[j])
            batch.finish(j)
        if done.all():
            break
        if done.any():  # the ended runs leave: the rest step on alone
            keep = np.flatnonzero(~done)
            index, batch = index[keep], batch.take(keep)
            law.target = tuple(c[keep] for c in law.target)
            effort.torque_integral = effort.torque_integral[keep]
        torque = law.torque(unit(batch.state[:4]), batch.state[4:7])
        if torque is None:
            raise BatchFailed('a state the controller cannot use')
        batch.set_control(saturate(torque, limit))
        effort.add_step(batch, grid.period)
        for _ in range(grid.substeps):
            batch.step(step)
        if not step:
            batch.advance(grid.period)
    return [Run(_trajectory(sim, snaps, run, ends[run], grid.every), [], _effort(value))
            for run, (sim, value) in enumerate(zip(sims, figures))]


def _trajectory(sim, snaps, run, end, every):
    """Run run's Trajectory from the batch's snapshots: its samples as run_loop keeps them."""
    t, states, flows, controls = [], [], [], []
    for k, index, time, state, flow, control in snaps:
        if k > end:
            break
        if k % every and k != end:
            continue
        j = np.searchsorted(index, run)
        t.append(time)
        states.append(state[:, j])
        flows.append(flow[j])
        controls.append(tuple(control[:, j].tolist()))
    return sampling.trajectory(sim, t, states, flows, controls)


def _effort(torque_integral):
    effort = Effort()
    effort.torque_integral = torque_integral
    return effort
