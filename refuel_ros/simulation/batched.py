"""Many adaptive runs at once, each with its own steps (issue 20): in orbit with the
environment, or torque-free.

Each run keeps its own logic: ``adaptive.plan`` cuts it into flow pieces, locates its shadow
crossings and takes its samples, as it does alone; only the DOP853 solves it asks for are done
here, together. The batch is one DOP853 per run, held in columns (simulation/dop853.py): every
run has its own t, h, acceptance and rejection, t_eval and events, so a flow stop or a shadow
crossing in one run neither shortens another's steps nor moves its events. A step of the
batch is one attempt of every run at once, and the right-hand side is ``rhs.rhs`` itself on
(N,) arrays, with a Stack (the runs seen as one Simulator whose numbers are arrays,
dynamics/generic.py) in its place: the batch has no equations of its own. A run starts each
solve from its own scalar right-hand side (its f and first step) and finds its events on its
own dense output. It rounds as it does alone (dop853.py sums in a fixed order; generic.py
keeps pow() out), so each run equals its run alone bit for bit (test/test_batched.py), with
whichever runs it shares the batch.
"""
from functools import partial

import numpy as np

from ..dynamics.eom import InertiaPolynomial
from ..dynamics.parts import Coupling
from ..environment.model import Environment
from ..environment.orbit import R_EARTH
from ..errors import SimulationError
from . import adaptive, dop853
from .bounds import OMEGA_LIMIT, ORBIT_RADIUS_MAX


class BatchFailed(Exception):
    """A run of the batch left the state a spacecraft can have: run them one by one, where
    each stops with its own message."""


def unbatchable(sim):
    """Why sim cannot join an adaptive batch (a short phrase), or None. The loop, sensors
    and fixed steps are the caller's to refuse (study/execute.py)."""
    if sim.parts:
        return 'parts moving inside, ' + ', '.join(p.name for p in sim.parts)
    if sim.ramp_s > 0.0:
        return 'a flow ramp'
    return None


def stackable(sims):
    """None if sims can be one Stack (the same state layout and models, numbers apart), else
    why not."""
    first = sims[0]
    if any(len(s._state) != len(first._state) for s in sims):
        return 'runs with and without an orbit'
    if first.environment is not None:
        if any(s.scenario.orbit.j2 != first.scenario.orbit.j2 for s in sims):
            return 'runs with and without J2'
        try:
            Environment.stacked([s.environment for s in sims])
        except ValueError as exc:
            return str(exc)
    return None


class Stack:
    """N Simulators without parts seen as one whose numbers are (N,) arrays: what rhs.rhs,
    rhs.derivative, the environment and the effort read of a Simulator, and nothing else."""

    _fast = True
    _coupling = Coupling(())  # no parts: no plumes, no loads, no plates turned
    _eff = 8  # where the parts' states would start
    wheels = rcs = None  # what control/effort.py asks of a closed loop's actuators

    def __init__(self, sims):
        first = sims[0]
        self.scenario = first.scenario  # its orbit's j2 only: the same in every run
        self.environment = None if first.environment is None else Environment.stacked(
            [s.environment for s in sims])
        self._poly = stacked_polynomial(sims)
        self._com0 = _columns([s._com0 for s in sims])
        self._com_shift = _columns([s._com_shift for s in sims])
        self.total_mass = np.array([s.total_mass for s in sims])
        self.control_torque = _columns([s.control_torque for s in sims])


def stacked_polynomial(sims):
    """An InertiaPolynomial whose coefficients are (N,) arrays, one element per run."""
    poly = InertiaPolynomial.__new__(InertiaPolynomial)
    for name in InertiaPolynomial.__slots__:
        setattr(poly, name, _columns([getattr(s._poly, name) for s in sims]))
    return poly


def _shadow(stack):
    """The stacked runs' shadow functions (simulation/adaptive.py's events), by boundary."""
    env = stack.environment
    return env.shadow_functions() if env is not None and 'srp' in env.sources else {}


def _columns(rows):
    return tuple(np.array(rows, dtype=float).T)


def advance_many(sims, durations, sample_period, rtol=adaptive.RTOL, atol=adaptive.ATOL):
    """``advance`` of every sim (each unbatchable() None, stackable together) for its
    duration, at once; returns their Trajectories. Raises BatchFailed if a run leaves the
    bounds (the sims are then spent: build them again to run alone)."""
    batch = _Batch(sims, rtol, atol)
    plans = [adaptive.plan(s, d, sample_period, rtol, atol) for s, d in zip(sims, durations)]
    out = [None] * len(sims)
    try:
        for j, p in enumerate(plans):
            batch.next(j, p, None, out)
        while batch.columns.live.any():
            for j, result in batch.step():
                batch.next(j, plans[batch.run[j]], result, out)
            batch.narrow()
    except (SimulationError, dop853.StepTooSmall) as exc:
        raise BatchFailed(str(exc)) from None
    return out


class _Batch:
    """The runs' solves in dop853.Columns, with rhs.rhs on the Stack as their derivative.
    Column j holds run ``run[j]``; runs that have ended leave the columns (``narrow``)."""

    NARROW = 0.75  # the columns narrow to the live runs once fewer than this share is live

    def __init__(self, sims, rtol, atol):
        self.n, self.runs = len(sims[0]._state), len(sims)
        self.sims, self.run = list(sims), np.arange(len(sims))
        self.stack = Stack(sims)
        self.rate = np.zeros(self.runs)  # each run's ṁ on its flow piece
        self.columns = dop853.Columns(self._fun, self.n, self.runs, rtol, atol)
        self.solves = [None] * self.runs
        self.shadow = _shadow(self.stack)
        self.g = {kind: np.ones(self.runs) for kind in self.shadow}  # events' last values
        self.direction = {kind: np.zeros(self.runs) for kind in self.shadow}

    def next(self, j, plan, result, out):
        """Send column j's plan its result (None to start it) and start the Solve it asks
        next (its f and first step from the run alone, as alone)."""
        try:
            request = next(plan) if result is None else plan.send(result)
        except StopIteration as end:
            out[self.run[j]] = end.value
            return
        if request.seg[2] != 0.0:
            raise ValueError('a batch runs constant flow pieces only')
        events = adaptive.bound_events(request)
        self.rate[j] = request.seg[1]
        self.columns.start(j, request.t0, request.y0, request.t_end,
                           partial(adaptive.ivp_rhs, request.sim, seg=request.seg))
        solve = dop853.Solve(request.t0, request.y0, request.t_eval, events)
        for k, e in enumerate(events):  # the batch's copy of the events' state, by kind
            self.g[e.kind][j], self.direction[e.kind][j] = solve.g[k], e.direction
        self.solves[j] = solve

    def narrow(self):
        """Drop the columns of runs that have ended once they are many: a batch whose runs
        end at different times (a Monte Carlo over the flow rate: 800 to 3000 s) would
        otherwise evaluate them all to the end. Nothing else changes: every operation is a
        run's own."""
        live = self.columns.live
        if not live.any() or np.count_nonzero(live) > self.NARROW * self.runs:
            return
        keep = np.flatnonzero(live)
        self.runs, self.run = len(keep), self.run[keep]
        self.sims = [self.sims[k] for k in keep]
        self.solves = [self.solves[k] for k in keep]
        self.stack = Stack(self.sims)
        self.shadow = _shadow(self.stack)
        self.rate = self.rate[keep]
        self.g = {kind: g[keep] for kind, g in self.g.items()}
        self.direction = {kind: d[keep] for kind, d in self.direction.items()}
        self.columns = self.columns.taken(keep)

    def step(self):
        """One attempt of every live run; [(run, OdeResult)] of the solves that ended."""
        c = self.columns
        accepted, t_old, y_old, h = c.step()
        if not accepted.size:
            return []
        fired = self._events(accepted, c)
        times = {j: self.solves[j].sampled(c.t[j]) for j in accepted}
        need = [j for j in accepted if len(times[j]) or j in fired]
        step = None
        if need:
            ok = np.zeros(self.runs, dtype=bool)
            ok[need] = True
            step = dop853.Step(c, t_old, y_old, c.dense(ok, t_old, y_old, h))
        for j, which in fired.items():
            times[j] = self.solves[j].sampled(
                self.solves[j].crossed(which, step.of(j), t_old[j], c.t[j]))
        runs = np.concatenate([np.full(len(times[j]), j) for j in accepted])
        ys = step.at(runs, np.concatenate([times[j] for j in accepted])) if len(runs) else ()
        ended, at = [], 0
        for j in accepted:
            k = len(times[j])
            result = self.solves[j].record(times[j], ys[at:at + k] if k else
                                           np.empty((0, self.n)), c.t[j] >= c.t_end[j])
            at += k
            if result is not None:
                c.live[j] = False
                ended.append((j, result))
        return ended

    def _events(self, accepted, c):
        """{run: indices of its events fired} in the steps just accepted; every run's
        events' values move on (the batch's g, by kind)."""
        if not self.shadow:
            return {}
        rows = tuple(c.y.reshape(self.runs, self.n).T)
        fired = np.zeros(self.runs, dtype=bool)
        now = {}
        for kind, g in self.shadow.items():
            now[kind] = g(c.t, rows[8:11])
            fired |= dop853.active(self.g[kind], now[kind], self.direction[kind])
        moved = np.zeros(self.runs, dtype=bool)
        moved[accepted] = True
        out = {}
        for j in np.flatnonzero(fired & moved):
            kinds = [e.kind for e in self.solves[j].events]
            out[j] = np.flatnonzero([dop853.active(self.g[k][j], now[k][j], self.direction[k][j])
                                     for k in kinds])
        for kind in self.shadow:
            self.g[kind] = np.where(moved, now[kind], self.g[kind])
        return out

    def _fun(self, t, y):
        """rhs.rhs of every run at times t (N,) and states y (N·n,); BatchFailed where a
        run alone would stop (a state out of bounds, a derivative not finite)."""
        rows = y.reshape(self.runs, self.n)
        state = tuple(rows.T)
        out = np.empty((self.runs, self.n))
        with np.errstate(all='ignore'):
            out.T[:] = adaptive.rhs.rhs(self.stack, t, state, self.rate, 0.0)
        if not np.isfinite(out).all():
            raise BatchFailed('a derivative is not finite')
        check(rows)
        return out.ravel()


def check(rows):
    """BatchFailed if a run's state (a row of rows, (N, n)) is one bounds.out_of_bounds
    refuses: not finite, spinning past OMEGA_LIMIT, an orbit in the ground or past
    ORBIT_RADIUS_MAX. A run alone then stops with its own message."""
    with np.errstate(all='ignore'):
        bad = not np.isfinite(rows).all() or np.abs(rows[:, 4:7]).max() > OMEGA_LIMIT
        if rows.shape[1] > 8 and not bad:
            r = np.sqrt(np.add.reduce(rows[:, 8:11] * rows[:, 8:11], axis=1))
            bad = r.min() < R_EARTH or r.max() > ORBIT_RADIUS_MAX
    if bad:
        raise BatchFailed('a run left the bounds of a spacecraft')


class AdaptiveBatch:
    """Simulators sims (each unbatchable() None, stackable together, all at one time)
    advanced together a period at a time, each its own DOP853 solve of it as ``advance``
    alone (``advance_many``), for a closed loop (study/closed_loop.py): FixedBatch's face
    (simulation/batched_fixed.py), with each run's state in its own Simulator."""

    wheels = rcs = None  # a closed loop's effort (control/effort.py) asks

    def __init__(self, sims, rtol=adaptive.RTOL):
        self.sims, self.rtol, self.t = list(sims), rtol, sims[0].t

    @property
    def state(self):
        return tuple(np.array([s._state for s in self.sims]).T)

    @property
    def rate(self):
        return np.array([s.flow_rate for s in self.sims])

    @property
    def control_torque(self):
        return _columns([s.control_torque for s in self.sims])

    def set_control(self, torque):
        for sim, held in zip(self.sims, zip(*(np.asarray(c).tolist() for c in torque))):
            sim.control_torque = held

    def advance(self, duration):
        """Every run ``advance(duration, None)`` (unsampled), at once."""
        advance_many(self.sims, [duration] * len(self.sims), None, self.rtol)
        self.t = self.sims[0].t

    def take(self, keep):
        out = AdaptiveBatch([self.sims[j] for j in keep], self.rtol)
        out.t = self.t
        return out

    def finish(self, j):
        pass  # each Simulator holds its run

    def snapshot(self):
        return self.t, np.array(self.state), self.rate, np.array(self.control_torque)
