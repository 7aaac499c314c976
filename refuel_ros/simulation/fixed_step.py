"""Fixed-step RK4 (what sim_node runs each tick): each step split where the flow reaches a
tank limit, a ramp ends or a thruster switches, so no stage straddles a jump."""
import numpy as np

from ..dynamics.eom import rk4_step
from ..errors import InputError
from . import bounds, events, rhs, sampling
from .bounds import ARITHMETIC
from .state import axpy, unit


def rk4(sim, h, seg):
    """One RK4 step of h seconds on the flow piece seg = (t0, ṁ(t0), m̈)."""
    t0, rate, slope = seg
    if sim._fast and slope == 0.0 and sim.environment is None:
        sim._state = rk4_step(sim._state, h, rate, sim.control_torque, sim._poly)
        return
    t, s = sim.t, sim._state

    def f(ti, y):
        return rhs.rhs(sim, ti, y, rate + slope * (ti - t0), slope)
    k1 = f(t, s)
    k2 = f(t + 0.5 * h, axpy(s, 0.5 * h, k1))
    k3 = f(t + 0.5 * h, axpy(s, 0.5 * h, k2))
    k4 = f(t + h, axpy(s, h, k3))
    new = tuple(y + h / 6.0 * (a + 2.0 * (b + c) + d)
                for y, a, b, c, d in zip(s, k1, k2, k3, k4))
    x = s[7] + h * (rate + slope * (t - t0)) + 0.5 * slope * h * h
    sim._state = unit(new[:4]) + new[4:7] + (x,) + new[8:]


def step(sim, dt):
    """Advance dt seconds with one RK4 step (split at flow-limit events and ramp ends).
    Successive steps of one dt land exactly on base + k·dt."""
    before = sim.t, sim._state, sim._clock
    base, step_dt, k = sim._clock
    if step_dt != dt:
        base, step_dt, k = sim.t, dt, 0
    t_end = base + (k + 1) * dt
    try:
        while t_end - sim.t > 1e-12 * dt:
            rate, slope, seg_end = sim.flow.segment(sim.t, sim.transferred)
            t_hit = sim.limits.time_to_bound(rate, sim.transferred, slope)
            h = min(t_end - sim.t, t_hit, seg_end - sim.t, events.next_switch(sim) - sim.t)
            rk4(sim, h, (sim.t, rate, slope))
            sim.t = t_end if h == t_end - sim.t else sim.t + h
            if t_hit <= h:
                events.stop_at_bound(sim, rate + slope * h, sim.t)
            events.switches(sim)
        sim.t = t_end
        sim._clock = (base, step_dt, k + 1)
        problem = bounds.out_of_bounds(sim, sim._state)
    except ARITHMETIC + (np.linalg.LinAlgError,) as exc:
        problem = f'{type(exc).__name__} ({exc})'
    if problem:
        sim.t, sim._state, sim._clock = before  # keep the last good state
        bounds.stop(problem, before[0])


def run_fixed(sim, duration, dt, sample_period):
    """Fixed-step RK4 for duration s; Trajectory sampled every sample_period s (a multiple
    of dt), both ends included."""
    every = sample_period / dt
    if abs(every - round(every)) > 1e-9 or round(every) < 1:
        raise InputError(f'sample period {sample_period} s must be a multiple of the step '
                         f'{dt} s')
    every = int(round(every))
    steps = int(round(duration / dt))
    samples = [], [], [], [], []
    sampling.append(sim, samples, sim.t, sim._state, sim.flow_rate)
    for k in range(1, steps + 1):
        sim.step(dt)
        if k % every == 0 or k == steps:
            sampling.append(sim, samples, sim.t, sim._state, sim.flow_rate)
    return sampling.trajectory(sim, *samples)
