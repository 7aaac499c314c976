"""DOP853 for one run or many at once, each run with its own steps: scipy's method, step by
step (its tableau, its step-size control, its dense output, its event location), written so
that a run's arithmetic is the same alone and in a batch.

Why not scipy's solve_ivp: its linear combinations of stages are BLAS dot products, whose
rounding depends on the length of the vector (the kernel's blocking), so a run stacked with
others rounds differently from the run alone, and DOP853's step-size control at rtol 1e-11
turns that last bit into a different step sequence (a relative difference of 1e-9 in the
attitude after 300 s, measured). Here every combination is an elementwise sum in a fixed
order (``_combine``) and every norm a sum over one run's own contiguous row, so a run's bits
do not depend on how many runs share the arrays, or which.

States are held run-major: y[j·n:(j+1)·n] is run j's. ``fun(t, y)`` takes t (N,) and y
(N·n,) and returns the derivatives in the same layout.
"""
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as dop
from scipy.integrate._ivp.common import select_initial_step
from scipy.integrate._ivp.ivp import OdeResult, solve_event_equation
from scipy.integrate._ivp.rk import DOP853, MAX_FACTOR, MIN_FACTOR, SAFETY

STAGES = DOP853.n_stages
EXPONENT = -1.0 / (DOP853.error_estimator_order + 1)


class StepTooSmall(Exception):
    """A run needs a step below its time's round-off (DOP853's 'required step size is less
    than spacing between numbers')."""


def _row(coefficients):
    """(how many leading stages, their coefficients as a column) of one combination."""
    last = int(np.flatnonzero(coefficients)[-1]) + 1
    return last, coefficients[:last].reshape(-1, 1)


STAGE_ROWS = [_row(a[:s]) for s, a in enumerate(DOP853.A[:STAGES]) if s] + [_row(DOP853.B)]
EXTRA_ROWS = [_row(a[:s]) for s, a in enumerate(DOP853.A_EXTRA, start=STAGES + 1)]
E5, E3 = _row(DOP853.E5), _row(DOP853.E3)
D = DOP853.D.reshape(*DOP853.D.shape, 1)


def _combine(K, row):
    """Σ a_k K[k] over the row's stages, summed in order of k, elementwise (numpy reduces the
    leading axis of a C-contiguous array term by term; a zero coefficient adds ±0)."""
    last, a = row
    return np.add.reduce(K[:last] * a, axis=0)


class Columns:
    """N DOP853 solvers in columns. A step is one attempt of every live run: each with its
    own t, h and t_end; a run that is not live holds still (h = 0)."""

    def __init__(self, fun, n, runs, rtol, atol):
        self.fun, self.n, self.runs, self.rtol, self.atol = fun, n, runs, rtol, atol
        self.t, self.t_end = np.zeros(runs), np.zeros(runs)
        self.h_abs = np.zeros(runs)
        self.y, self.f = np.zeros(n * runs), np.zeros(n * runs)
        self.live = np.zeros(runs, dtype=bool)
        self.rejected = np.zeros(runs, dtype=bool)  # this step was rejected before
        self.K = np.empty((dop.N_STAGES_EXTENDED, n * runs))

    def taken(self, keep):
        """These Columns narrowed to the columns keep (in their order)."""
        out = Columns(self.fun, self.n, len(keep), self.rtol, self.atol)
        for name in ('t', 't_end', 'h_abs', 'live', 'rejected'):
            setattr(out, name, getattr(self, name)[keep])
        out.y = self.y.reshape(self.runs, self.n)[keep].ravel()
        out.f = self.f.reshape(self.runs, self.n)[keep].ravel()
        return out

    def cols(self, j):
        return slice(j * self.n, (j + 1) * self.n)

    def start(self, j, t0, y0, t_end, alone):
        """Run j from t0 (state y0) to t_end; alone(t, y): its own right-hand side, for the
        first derivative and the first step (scipy's select_initial_step)."""
        y0 = np.asarray(y0, dtype=float)
        f0 = np.asarray(alone(t0, y0), dtype=float)
        h0 = select_initial_step(alone, t0, y0, t_end, np.inf, f0, 1.0,
                                 DOP853.error_estimator_order, self.rtol, self.atol)
        self.t[j], self.t_end[j], self.h_abs[j] = t0, t_end, h0
        self.y[self.cols(j)], self.f[self.cols(j)] = y0, f0
        self.live[j], self.rejected[j] = True, False

    def step(self):
        """One attempt of every live run. Returns (accepted runs, t_old, y_old, h): the
        runs that moved on, and where from."""
        live, t = self.live, self.t
        min_step = 10.0 * np.abs(np.nextafter(t, np.inf) - t)
        if (live & self.rejected & (self.h_abs < min_step)).any():
            raise StepTooSmall(f'at t = {t[live & (self.h_abs < min_step)][0]:g} s')
        h_abs = np.where(~self.rejected & (self.h_abs < min_step), min_step, self.h_abs)
        t_new = np.where(live, np.minimum(t + h_abs, self.t_end), t)
        h = t_new - t
        y_new, f_new = self._rk_step(t, h)
        scale = self.atol + np.maximum(np.abs(self.y), np.abs(y_new)) * self.rtol
        error = self._error_norm(h, scale)
        ok = live & (error < 1.0)
        factor = SAFETY * np.where(error > 0.0, error, 1.0) ** EXPONENT
        grow = np.where(error == 0.0, MAX_FACTOR, np.minimum(MAX_FACTOR, factor))
        grow = np.where(self.rejected, np.minimum(1.0, grow), grow)
        shrink = np.maximum(MIN_FACTOR, factor)
        self.h_abs = np.abs(h) * np.where(ok, grow, np.where(live, shrink, 0.0))
        self.rejected = live & ~ok
        y_old = self.y
        if ok.any():
            wide = np.repeat(ok, self.n)
            self.y = np.where(wide, y_new, self.y)
            self.f = np.where(wide, f_new, self.f)
            self.t = np.where(ok, t_new, t)
        return np.flatnonzero(ok), t, y_old, h

    def _rk_step(self, t, h):
        """scipy's rk_step with each run's own t and h."""
        K, hh = self.K, np.repeat(h, self.n)
        K[0] = self.f
        for s, c in enumerate(DOP853.C[1:STAGES], start=1):
            K[s] = self.fun(t + c * h, self.y + _combine(K, STAGE_ROWS[s - 1]) * hh)
        y_new = self.y + hh * _combine(K, STAGE_ROWS[-1])
        f_new = self.fun(t + h, y_new)
        K[STAGES] = f_new
        return y_new, f_new

    def _error_norm(self, h, scale):
        """DOP853's error norm of each run (scipy's _estimate_error_norm, run by run)."""
        err5 = (_combine(self.K, E5) / scale).reshape(self.runs, self.n)
        err3 = (_combine(self.K, E3) / scale).reshape(self.runs, self.n)
        e5 = np.sqrt(np.add.reduce(err5 * err5, axis=1)) ** 2  # as np.linalg.norm, squared
        e3 = np.sqrt(np.add.reduce(err3 * err3, axis=1)) ** 2
        denom = e5 + 0.01 * e3
        zero = denom == 0.0  # e5 = e3 = 0: scipy's norm is 0
        return np.where(zero, 0.0, np.abs(h) * e5 / np.sqrt(np.where(zero, 1.0, denom) * self.n))

    def dense(self, ok, t_old, y_old, h):
        """Dop853DenseOutput's F (7, N·n) of the runs ok just accepted (the three extra
        stages; the other runs hold still)."""
        h = np.where(ok, h, 0.0)
        K, hh = self.K, np.repeat(h, self.n)
        base = np.where(np.repeat(ok, self.n), y_old, self.y)
        for s, c in enumerate(DOP853.C_EXTRA, start=STAGES + 1):
            K[s] = self.fun(t_old + c * h, base + _combine(K, EXTRA_ROWS[s - STAGES - 1]) * hh)
        F = np.empty((dop.INTERPOLATOR_POWER, self.n * self.runs))
        f_old = K[0]
        delta = self.y - y_old
        F[0] = delta
        F[1] = hh * f_old - delta
        F[2] = 2 * delta - hh * (self.f + f_old)
        F[3:] = hh * np.add.reduce(D * K, axis=1)
        return F


class Step:
    """The last accepted step of every run: where from (t_old, y_old) and its dense output
    F (7, N·n), run by run as scipy's Dop853DenseOutput (the same operations, so that a
    sample does not depend on how many runs are interpolated at once)."""

    def __init__(self, columns, t_old, y_old, F):
        self.n = columns.n
        self.t_old, self.t = t_old, columns.t.copy()
        self.y_old = y_old.reshape(columns.runs, columns.n)
        self.F = F.reshape(len(F), columns.runs, columns.n)

    def at(self, runs, times):
        """States (M, n) of runs (M,) at times (M,) within their last steps."""
        x = ((times - self.t_old[runs]) / (self.t[runs] - self.t_old[runs]))[:, None]
        y = np.zeros((len(runs), self.n))
        for i, f in enumerate(self.F[::-1]):
            y += f[runs]
            y *= x if i % 2 == 0 else 1 - x
        return y + self.y_old[runs]

    def of(self, j):
        """Run j's dense output, y(t) of shape (n,) (for the event's root finder)."""
        runs = np.array([j])
        return lambda t: self.at(runs, np.array([t], dtype=float))[0]


def active(g, g_new, directions):
    """Mask of events that changed sign the way they are armed (scipy's find_active_events,
    for arrays of runs)."""
    up = (g <= 0) & (g_new >= 0)
    down = (g >= 0) & (g_new <= 0)
    return (up & (directions > 0)) | (down & (directions < 0)) | ((up | down) & (directions == 0))


class Solve:
    """One run's solve_ivp bookkeeping on top of Columns: its t_eval, its terminal events
    (functions event(t, y) with .direction) and what it has sampled."""

    def __init__(self, t0, y0, t_eval, events):
        self.t_eval, self.done = t_eval, 0
        self.ts, self.ys = [], []
        self.events = events
        self.g = np.array([e(t0, y0) for e in events], dtype=float)
        self.directions = np.array([e.direction for e in events], dtype=float)
        self.t_events, self.y_events = [[] for _ in events], [[] for _ in events]
        self.status = None

    def sampled(self, t):
        """The t_eval up to t not sampled yet (the samples of the step to t)."""
        return self.t_eval[self.done:np.searchsorted(self.t_eval, t, side='right')]

    def crossed(self, fired, sol, t_old, t):
        """Events fired (indices) in the step t_old -> t: the first root ends the solve
        (scipy's solve_event_equation on the run's dense output sol); returns where."""
        roots = [solve_event_equation(self.events[k], sol, t_old, t) for k in fired]
        first = int(np.argmin(roots))  # every event here is terminal
        t = roots[first]
        self.t_events[fired[first]].append(t)
        self.y_events[fired[first]].append(sol(t))
        self.status = 1
        return t

    def record(self, times, ys, finished):
        """The samples at times (k,), states ys (k, n); the OdeResult if the solve ends
        here (an event, or finished), else None."""
        if len(times):
            self.ts.append(times)
            self.ys.append(ys.T)
            self.done += len(times)
        if self.status is None and finished:
            self.status = 0
        if self.status is None:
            return None
        n = ys.shape[1]
        return OdeResult(
            t=np.hstack(self.ts) if self.ts else np.array([]),
            y=np.hstack(self.ys) if self.ys else np.empty((n, 0)), status=self.status,
            success=True, message='', t_events=[np.asarray(te) for te in self.t_events],
            y_events=[np.asarray(ye) for ye in self.y_events])


def solve_ivp(fun, t0, y0, t_end, t_eval, events, rtol, atol):
    """One run: scipy's solve_ivp(fun, (t0, t_end), y0, 'DOP853', t_eval=t_eval,
    events=events) with terminal events, on Columns of one."""
    alone = lambda t, y: np.asarray(fun(t, y), dtype=float)  # noqa: E731
    columns = Columns(lambda t, y: alone(float(t[0]), y), len(y0), 1, rtol, atol)
    columns.start(0, t0, y0, t_end, alone)
    run = Solve(t0, columns.y.copy(), t_eval, events)
    one = np.zeros(1, dtype=int)
    while True:
        try:
            accepted, t_old, y_old, h = columns.step()
        except StepTooSmall as exc:
            return OdeResult(success=False, status=-1, message=f'step size too small {exc}')
        if not accepted.size:
            continue
        t, y = float(columns.t[0]), columns.y
        g_new = np.array([e(t, y) for e in events], dtype=float)
        fired = np.flatnonzero(active(run.g, g_new, run.directions))
        run.g = g_new
        times = run.sampled(t)
        step = None
        if fired.size or times.size:
            step = Step(columns, t_old, y_old, columns.dense(columns.live, t_old, y_old, h))
        if fired.size:
            times = run.sampled(run.crossed(fired, step.of(0), t_old[0], t))
        ys = step.at(np.repeat(one, len(times)), times) if len(times) else np.empty((0, len(y0)))
        result = run.record(times, ys, t >= t_end)
        if result is not None:
            return result
