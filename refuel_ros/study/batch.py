"""Many runs of the thesis's rigid stack integrated as one vectorised system.

Runs without effectors, orbit, ramp or sensors follow eom.py's equations alone (q, ω, x; the
−İ_C ω term). A batch stacks their states component-major, y = (q_w[N], …, ω_z[N], x[N]), and
one DOP853 integrates them with a step the batch shares. Its error norm is the largest of the
runs' own norms (the RMS that each run's own solve_ivp takes), so no run is integrated more
loosely than alone. The right-hand side is eom.rates itself, called on arrays (it is only
arithmetic), and the outputs are each run's Simulator._sample on arrays of states: the batch
has no equations of its own. Each run's flow stops exactly at its tank limit (the time is
linear in x): the batch restarts there, keeping its step.
"""
import numpy as np
from scipy.integrate._ivp.rk import DOP853

from ..dynamics.eom import InertiaPolynomial, rates
from ..dynamics.output import Trajectory
from ..simulation import ATOL, OMEGA_LIMIT, RTOL
from ..errors import SimulationError
from ..sensors.suite import SensorSuite

STATE = 8  # q (4), ω (3), x
ZERO = (0.0, 0.0, 0.0)


def unbatchable(sim, loop=None, step=None):
    """Why the run of Simulator sim cannot join a batch (a short phrase), or None."""
    if loop:
        return 'a controller in the loop'
    if step:
        return 'a fixed --step (the batch is adaptive)'
    if sim.environment is not None:
        return 'an orbit (the environment is not vectorised yet)'
    if sim.parts:
        return 'parts moving inside (' + ', '.join(p.name for p in sim.parts) + ')'
    if sim.ramp_s > 0.0:
        return 'a flow ramp'
    if SensorSuite(sim.scenario.sensors).present:
        return 'sensors'
    return None


class BatchFailed(Exception):
    """A run of the batch left the state a spacecraft can have: run them one by one."""


class BatchDOP853(DOP853):
    """DOP853 on ``runs`` runs stacked component-major: the step's error norm is the largest
    of the runs' own (scipy's DOP853 norm, per run)."""

    def __init__(self, fun, t0, y0, t_bound, runs=1, **options):
        self.runs = runs
        super().__init__(fun, t0, y0, t_bound, **options)

    def _estimate_error_norm(self, K, h, scale):
        err5 = (np.dot(K.T, self.E5) / scale).reshape(-1, self.runs)
        err3 = (np.dot(K.T, self.E3) / scale).reshape(-1, self.runs)
        e5 = np.sum(err5 * err5, axis=0)
        e3 = np.sum(err3 * err3, axis=0)
        denom = e5 + 0.01 * e3
        ok = denom > 0.0
        norms = np.zeros(self.runs)
        norms[ok] = np.abs(h) * e5[ok] / np.sqrt(denom[ok] * err5.shape[0])
        return float(norms.max())


def output_grid(duration, rate_hz):
    """Sample times of one run as runs.run_simulation takes them: every 1/rate_hz s from 0,
    and the end at duration exactly."""
    period = 1.0 / rate_hz
    samples = int(np.floor(duration * rate_hz + 1e-9))
    grid = period * np.arange(samples + 1)
    if duration - samples * period > 1e-9 * max(1.0, duration):
        return np.append(grid, duration)
    grid[-1] = duration
    return grid


def integrate(sims, durations, rate_hz, rtol=RTOL, atol=ATOL):
    """Run every Simulator of sims (each unbatchable() None, at t = 0) for its duration; returns
    their Trajectories sampled as run_simulation samples them, and leaves each sim at its end
    with its flow-stop events. Raises BatchFailed if a run leaves the bounds of a spacecraft."""
    n = len(sims)
    y = np.array([s._state for s in sims], dtype=float).T.copy()
    poly = _stacked_polynomial(sims)
    rate = np.array([s.flow_rate for s in sims])
    stop = np.array([s.limits.time_to_bound(r, s.transferred) for s, r in zip(sims, rate)])
    rate0 = rate.copy()
    grids = [output_grid(d, rate_hz) for d in durations]
    times = np.unique(np.concatenate(grids))
    end = times[-1]
    states = np.empty((len(times), STATE, n))

    def fun(t, flat):
        state = flat.reshape(STATE, n)
        inertia, inertia_dot, inverse = poly.at(state[7], rate)
        return np.concatenate(rates(state, inertia, inertia_dot, inverse, ZERO) + (rate,))

    t, h, done = 0.0, None, 0
    for b in sorted({float(s) for s in stop if s < end}) + [end]:
        last = b == end
        pick = np.count_nonzero((times <= b) if last else (times < b)) - done
        y, h = _segment(fun, t, b, y, h, times[done:done + pick], states[done:done + pick],
                        rtol, atol)
        done += pick
        hit = stop == b
        for j in np.flatnonzero(hit):
            bound = sims[j].limits.high if rate[j] > 0.0 else sims[j].limits.low
            y[7, j] = bound
            sims[j]._state = sims[j]._state[:7] + (bound,)
            sims[j].events.append((b, sims[j].flow_stop_reason
                                   or sims[j].limits.reason(rate[j])))
        rate[hit] = 0.0
        t = b
    return [_trajectory(sim, times, states[:, :, j], grid, rate0[j], stop[j])
            for j, (sim, grid) in enumerate(zip(sims, grids))]


def _stacked_polynomial(sims):
    """An InertiaPolynomial whose coefficients are (N,) arrays, one element per run."""
    poly = InertiaPolynomial.__new__(InertiaPolynomial)
    for name in InertiaPolynomial.__slots__:
        columns = np.array([getattr(s._poly, name) for s in sims], dtype=float).T
        setattr(poly, name, tuple(columns))
    return poly


def _segment(fun, t0, t1, y, h, at, into, rtol, atol):
    """DOP853 on the batch from t0 to t1 (states y (8, N)) at a constant flow; writes the
    dense-output states at times `at` into `into`. Returns (y at t1, the step to go on with)."""
    n = y.shape[1]
    k = 0
    if len(at) and at[0] == t0:
        into[0] = y
        k = 1
    if t1 <= t0:
        return y, h
    first = min(h, t1 - t0) if h else None
    solver = BatchDOP853(fun, t0, y.ravel(), t1, runs=n, rtol=rtol, atol=atol,
                         first_step=first)
    while solver.status == 'running':
        solver.step()
        if solver.status == 'failed':
            raise BatchFailed(f'DOP853 failed at t = {solver.t:g} s')
        state = solver.y.reshape(STATE, n)
        if not np.isfinite(state).all() or np.abs(state[4:7]).max() > OMEGA_LIMIT:
            raise BatchFailed(f'a run left the bounds at t = {solver.t:g} s')
        j = k + int(np.searchsorted(at[k:], solver.t, side='right'))
        if j > k:
            into[k:j] = solver.dense_output()(at[k:j]).T.reshape(j - k, STATE, n)
            k = j
    y = solver.y.reshape(STATE, n).copy()
    y[:4] /= np.sqrt(np.sum(y[:4] * y[:4], axis=0))  # as each single run does at a restart
    return y, solver.h_abs


def _trajectory(sim, times, states, grid, rate, stop):
    """Run sim's Trajectory at its grid from the batch's states (len(times), 8) and leave sim
    at its last sample."""
    index = np.searchsorted(times, grid)
    t = times[index]
    s = states[index]
    flows = np.where(t < stop, rate, 0.0)
    columns = sim._sample(t, tuple(s.T), flows, ZERO)
    sim.t = float(t[-1])
    sim._state = tuple(float(c) for c in s[-1])
    if not np.isfinite(s).all():
        raise SimulationError(f'the batched run ended with a state that is not finite '
                              f'at t = {sim.t:g} s')
    return Trajectory.from_columns(columns, len(t))
