"""Adaptive DOP853 (offline runs): one solve per flow piece, the end of the flow, ramp ends,
thruster windows and switches as breakpoints, shadow boundaries located as terminal events."""
import math
from dataclasses import dataclass
from functools import partial

import numpy as np

from . import bounds, dop853, events as flow_events, rhs, sampling
from .bounds import ARITHMETIC
from .state import unit

# DOP853 defaults: one advance over a full transfer keeps the torque-free H drift below 1e-10
# relative however the run is chunked (3e-11 measured over every mission case; 1e-10 gave 4e-10).
RTOL, ATOL = 1e-11, 1e-14


def advance(sim, duration, sample_period, rtol=RTOL, atol=ATOL, progress=None):
    """Integrate adaptively (DOP853) for duration s and return the Trajectory sampled every
    sample_period s from the current time (both ends included). progress(done, total) is
    told the samples passed as the solve goes, from inside it: a run cut into pieces for its
    progress restarted DOP853 at each piece (2 to 8 times the work)."""
    n = int(math.floor(duration / (sample_period or duration) + 1e-9))
    report = _Report(progress, sim.t, sample_period, n) if progress else None
    return drive(plan(sim, duration, sample_period, rtol, atol), partial(solve, report=report))


def drive(steps, answer):
    """Run a plan to its end, each Solve it asks for answered by answer(Solve); returns
    what the plan returns (simulation/batched.py answers many plans at once)."""
    try:
        request = next(steps)
        while True:
            request = steps.send(answer(request))
    except StopIteration as end:
        return end.value


@dataclass
class Solve:
    """One DOP853 solve a run asks for: from t0 (state y0) to t_end, samples at t_eval,
    on the flow piece seg = (t0 of the piece, ṁ, m̈), stopping at the first of events."""

    sim: object
    t0: float
    t_end: float
    y0: np.ndarray
    t_eval: np.ndarray
    seg: tuple
    events: list
    rtol: float
    atol: float


def solve(request, report=None):
    """One run's Solve, DOP853 (simulation/dop853.py: scipy's method, in a fixed order of
    summation so that a batch of runs rounds as each run alone); an OdeResult."""
    r = request
    return dop853.solve_ivp(partial(ivp_rhs, r.sim, seg=r.seg, report=report), r.t0, r.y0,
                            r.t_end, r.t_eval, bound_events(r), r.rtol, r.atol)


def bound_events(request):
    """The Solve's events as event(t, y) on its flow piece (solve_ivp's args), each with
    its direction and shadow boundary (kind)."""
    events = [partial(e, seg=request.seg) for e in request.events]
    for wrapped, e in zip(events, request.events):
        wrapped.direction, wrapped.kind = e.direction, e.kind
    return events


def plan(sim, duration, sample_period, rtol=RTOL, atol=ATOL):
    """The run of ``advance`` as a generator: it yields each Solve it needs, is sent the
    result, and returns the Trajectory (None for sample_period None: the solves of a single
    period, unsampled, as a closed loop takes them). One run's logic, however its solves
    are done."""
    sampled = sample_period is not None
    sample_period = sample_period if sampled else duration
    n = int(math.floor(duration / sample_period + 1e-9))
    end = sim.t + duration
    times = sim.t + sample_period * np.arange(n + 1)
    if times[-1] < end - 1e-9:
        times = np.append(times, end)
    else:
        times[-1] = end  # exactly: chunked runs land on their targets
    samples = [], [], [], [], []
    sim._clock = (sim.t, None, 0)
    while True:
        rate, slope, ramp_end = sim.flow.segment(sim.t, sim.transferred)
        t_bound = sim.t + sim.limits.time_to_bound(rate, sim.transferred, slope)
        t_break = next((b for b in sim._breaks if b > sim.t), math.inf)
        seg_end = min(times[-1], t_bound, t_break, ramp_end, flow_events.next_switch(sim))
        # a sample at the instant the flow stops shows the flow after the stop, also
        # when it ends the run (a chunked run then equals one advance)
        last = seg_end >= times[-1] and t_bound > seg_end
        mask = (times >= sim.t) & ((times <= seg_end) if last else (times < seg_end))
        t0 = sim.t
        yield from integrate(sim, seg_end, (t0, rate, slope), times[mask], rtol, atol, samples)
        if t_bound <= seg_end:
            flow_events.stop_at_bound(sim, rate + slope * (sim.t - t0), sim.t)
        flow_events.switches(sim)
        if last:
            break
    sim._clock = (sim.t, None, 0)
    return sampling.trajectory(sim, *samples) if sampled else None


def integrate(sim, t_end, seg, t_eval, rtol, atol, samples):
    """DOP853 from sim.t to t_end on one flow piece (a generator of Solves, as ``plan``);
    appends samples at t_eval. Shadow boundaries are located as terminal events and the
    integration restarts there, so no step straddles a switch of the SRP."""
    t0, rate, slope = seg
    pending = t_eval
    if t_end <= sim.t:
        for _ in pending:
            sampling.append(sim, samples, sim.t, sim._state, rate + slope * (sim.t - t0))
        return
    while sim.t < t_end:
        events = shadow_events(sim)
        grid = np.append(pending[pending < t_end], t_end)  # t_end last, requested or not
        sol = yield Solve(sim, sim.t, t_end, np.array(sim._state), grid, seg, events, rtol,
                          atol)
        if not sol.success:
            raise RuntimeError(f'integration failed at t = {sim.t:g} s: {sol.message}')
        if sol.status == 1:  # a shadow boundary
            which = next(i for i, te in enumerate(sol.t_events) if len(te))
            stop, y_end = float(sol.t_events[which][0]), sol.y_events[which][0]
            kind = events[which].kind
            sim._side[kind] = -sim._side[kind]
            sim.shadow_events.append((stop, sim.environment.shadow_name(
                kind, sim._side[kind] > 0)))
            done = np.count_nonzero(np.asarray(sol.t) < stop)
        else:
            stop, y_end, done = t_end, sol.y[:, -1], len(pending)
        ts = np.asarray(sol.t)[:done]
        sampling.extend(sim, samples, ts, np.asarray(sol.y).T[:done], rate + slope * (ts - t0))
        pending = pending[done:]
        y_end = tuple(y_end.tolist())
        sim._state = unit(y_end[:4]) + y_end[4:]
        sim.t = stop


def shadow_events(sim):
    """solve_ivp events for the shadow boundaries, each armed for its next crossing only
    (a restart sits on the boundary it just crossed)."""
    if sim.environment is None or 'srp' not in sim.environment.sources:
        return []
    out = []
    for kind, g in sim.environment.shadow_functions().items():
        if kind not in sim._side:
            sim._side[kind] = 1.0 if g(sim.t, sim._state[8:11]) >= 0.0 else -1.0

        def event(t, y, seg, g=g):
            return g(t, y[8:11])
        event.terminal, event.direction, event.kind = True, -sim._side[kind], kind
        out.append(event)
    return out


class _Report:
    """Tells progress(done, total) the samples passed, every EVERY right-hand sides."""

    EVERY = 2000

    def __init__(self, progress, start, period, total):
        self.progress, self.start, self.period, self.total = progress, start, period, total
        self.calls = self.done = 0

    def __call__(self, t):
        self.calls += 1
        if self.calls % self.EVERY == 0:  # a rejected step may have looked further ahead
            done = int((t - self.start) / self.period)
            self.done = max(self.done, min(self.total, done))
            self.progress(self.done, self.total)


def ivp_rhs(sim, t, y, seg, report=None):
    if report is not None:
        report(t)
    state = tuple(y.tolist())
    t0, rate, slope = seg
    mdot = rate + slope * (t - t0)
    try:
        out = rhs.rhs(sim, t, state, mdot, slope)
    except ARITHMETIC + (np.linalg.LinAlgError,) as exc:
        bounds.stop(f'{type(exc).__name__} ({exc})', t)
    total = sum(out)
    problem = bounds.out_of_bounds(sim, state) or (
        'a derivative is not finite' if total - total != 0.0 else None)
    if problem:  # stop at once: DOP853 would shrink its step for ever
        bounds.stop(problem, t)
    return np.array(out)
