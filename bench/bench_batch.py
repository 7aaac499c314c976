"""Batched adaptive runs against the same runs alone (issue 20), in one process, one core.

1. Per-run cost of a Monte Carlo of Orbital Express in its orbit with the mission
   environment (gravity gradient, drag, SRP with its shadow), the study's draws (docs/study.md),
   N runs at once (simulation/batched.py), against the same runs one at a time.
2. The same torque-free (no orbit).
3. A single run: simulation/dop853.py against scipy's solve_ivp on the same right-hand side
   (what adaptive runs used before), interleaved, CPU time.
4. The closed loop: the example controller (PD attitude hold, ideal torque, the true state,
   10 Hz, RK4 at 0.1 s, as `make study`'s effort runs) over the same draws in orbit, N runs at
   once (study/closed_loop.py) against the loop of `refuel simulate --controller pd` alone;
   then the torque-free rate damping (kp = 0), every run --loop-duration s; then in orbit
   adaptively (each period a DOP853 solve), --adaptive-loop-duration s.

What libm costs the batch (dynamics/generic.py takes the C library's exp, sin, ... element by
element): the in-orbit batch is timed again with numpy's own functions put in their place,
unchecked (on an AVX-512 CPU they round differently).

Each batch is checked against its runs alone (bit for bit) before it is timed.

    python bench/bench_batch.py [--runs 256] [--alone 8] [--loop-duration 600]
"""
import argparse
import contextlib
import copy
import importlib
import time
from functools import partial

import numpy as np
from scipy.integrate import solve_ivp

from refuel_ros.control.gnc import PD_DEFAULTS
from refuel_ros.runs import default_duration, simulate
from refuel_ros.scenario import load_scenario, scenario_data, scenario_from_dict
from refuel_ros.simulation import Simulator, adaptive
from refuel_ros.simulation.batched import advance_many
from refuel_ros.study.cases import torque_free
from refuel_ros.study.closed_loop import run_loops


def variants(count, free):
    """count draws of the study's Monte Carlo keys (docs/study.md), as the sweep draws."""
    base = scenario_data(open(load_scenario('oe_astro_nextsat').source).read())
    rng = np.random.default_rng(2026)
    out = []
    for i in range(count):
        d = copy.deepcopy(base)
        d['bodies'][0]['mass'] = float(rng.normal(700.0, 35.0))
        d['bodies'][1]['mass'] = float(rng.normal(200.0, 10.0))
        d['bodies'][0]['shape']['size'][0] = float(rng.uniform(1.6, 2.0))
        d['orbit']['altitude'] = float(rng.uniform(470e3, 510e3))
        d['attitude']['angular_velocity'] = [0.0, float(rng.normal(0.01, 0.002)),
                                             float(rng.normal(0.005, 0.001))]
        d['transfer']['rate'] = float(rng.uniform(0.005, 0.02))
        d['environment']['drag']['cd'] = float(rng.normal(2.2, 0.1))
        scenario = scenario_from_dict(d, f'draw {i}')
        out.append(torque_free(scenario) if free else scenario)
    return out


def cpu(fn):
    t0 = time.process_time()
    out = fn()
    return time.process_time() - t0, out


@contextlib.contextmanager
def numpy_math():
    """generic.py's exp, sin, cos, asin, acos, atan2 replaced by numpy's, where imported."""
    from refuel_ros.dynamics import generic
    names = {'exp': np.exp, 'sin': np.sin, 'cos': np.cos, 'asin': np.arcsin,
             'acos': np.arccos, '_atan2': np.arctan2}
    modules = [importlib.import_module(f'refuel_ros.{m}') for m in (
        'dynamics.generic', 'dynamics.rotation', 'environment.sun', 'environment.atmosphere',
        'environment.magnetic')]
    saved = [(m, n, getattr(m, n)) for m in modules for n in names if hasattr(m, n)]
    for m, n, f in saved:
        setattr(m, n, generic._either(f, names[n]) if n != '_atan2' else names[n])
    try:
        yield
    finally:
        for m, n, f in saved:
            setattr(m, n, f)


def monte_carlo(label, free, runs, alone_count):
    """The batch's CPU time per run against the runs alone: ALONE of them (spread over the
    draws) one at a time, scaled by simulated time (the draws' durations differ 4-fold)."""
    scenarios = variants(runs, free)
    durations = [default_duration(s) for s in scenarios]
    picked = list(range(0, runs, max(1, runs // alone_count)))[:alone_count]
    alone, singles = cpu(lambda: [Simulator(scenarios[k]).advance(durations[k], 1.0)
                                  for k in picked])
    together, batch = cpu(lambda: advance_many([Simulator(s) for s in scenarios], durations,
                                               1.0))
    for k, a in zip(picked, singles):
        b = batch[k]
        assert np.array_equal(a.quaternion, b.quaternion) and np.array_equal(a.omega, b.omega)
    per_second = alone / sum(durations[k] for k in picked)
    per_alone, per_batch = per_second * sum(durations) / runs, together / runs
    print(f'{label}: {runs} runs of {min(durations):.0f}-{max(durations):.0f} s at 1 Hz; '
          f'alone {per_alone * 1e3:.0f} ms per run ({len(picked)} runs timed, per simulated '
          f'second), batched {per_batch * 1e3:.1f} ms per run: {per_alone / per_batch:.1f}x')
    if not free:
        with numpy_math():
            unchecked, _ = cpu(lambda: advance_many([Simulator(s) for s in scenarios],
                                                    durations, 1.0))
        print(f'  the same batch with numpy\'s exp, sin, ... (unchecked): '
              f'{unchecked / runs * 1e3:.1f} ms per run; libm costs {together / unchecked:.2f}x')


def closed_loop(label, free, runs, alone_count, duration, step=0.1):
    """The batched closed loop's CPU time per run against ALONE of the runs one at a time
    (step None: adaptive, each period a DOP853 solve)."""
    scenarios = variants(runs, free)
    loop = {'controller': 'pd', 'actuator': 'torque', 'feedback': 'truth',
            'kp': 0.0 if free else PD_DEFAULTS['kp'], 'kd': PD_DEFAULTS['kd'],
            'k_null': PD_DEFAULTS['k_null'], 'control_hz': 10.0, 'max_control_torque': 10.0}
    picked = list(range(0, runs, max(1, runs // alone_count)))[:alone_count]
    alone, singles = cpu(lambda: [simulate(Simulator(scenarios[k]), duration, 1.0, step, 1e-11,
                                           lambda d, t: None, loop) for k in picked])
    together, batch = cpu(lambda: run_loops([Simulator(s) for s in scenarios],
                                            [duration] * runs, 1.0, step, loop))
    for k, a in zip(picked, singles):
        b = batch[k]
        assert np.array_equal(a.trajectory.quaternion, b.trajectory.quaternion)
        assert a.effort.torque_integral == b.effort.torque_integral
    per_alone, per_batch = alone / len(picked), together / runs
    how = f'RK4 {step:g} s' if step else 'DOP853'
    print(f'closed loop, {label}: {runs} runs of {duration:g} s, PD at 10 Hz, {how}; '
          f'alone {per_alone * 1e3:.0f} ms per run ({len(picked)} runs timed), batched '
          f'{per_batch * 1e3:.1f} ms per run: {per_alone / per_batch:.1f}x')


def single(name, duration, repeats=3):
    """One solve of a run (its first flow piece, to its first event): simulation/dop853.py
    against scipy's solve_ivp, the same right-hand side, events and samples."""
    scenario = load_scenario(name)
    request = next(adaptive.plan(Simulator(scenario), duration, 1.0))
    ours, theirs = [], []
    for _ in range(repeats):
        ours.append(cpu(lambda: adaptive.solve(request))[0])
        events = request.events or None
        theirs.append(cpu(lambda: solve_ivp(
            partial(adaptive.ivp_rhs, request.sim), (request.t0, request.t_end), request.y0,
            method='DOP853', t_eval=request.t_eval, rtol=request.rtol, atol=request.atol,
            args=(request.seg,), events=events))[0])
    print(f'one solve of {name} (to {request.t_end:.0f} s or its first event): dop853.py '
          f'{min(ours) * 1e3:.0f} ms, solve_ivp {min(theirs) * 1e3:.0f} ms (best of {repeats}): '
          f'{min(ours) / min(theirs):.2f}x')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=256)
    parser.add_argument('--alone', type=int, default=8)
    parser.add_argument('--loop-duration', type=float, default=600.0)
    parser.add_argument('--adaptive-loop-duration', type=float, default=120.0)
    parser.add_argument('--only-loop', action='store_true', help='section 4 only')
    args = parser.parse_args()
    if args.only_loop:
        closed_loop('in orbit', False, args.runs, args.alone, args.loop_duration)
        closed_loop('torque-free', True, args.runs, args.alone, args.loop_duration)
        closed_loop('in orbit', False, args.runs, args.alone, args.adaptive_loop_duration, None)
        return
    monte_carlo('in orbit, mission environment', False, args.runs, args.alone)
    monte_carlo('torque-free', True, args.runs, args.alone)
    single('trmm_100', 600.0)
    single('centaur_10', 600.0)
    closed_loop('in orbit', False, args.runs, args.alone, args.loop_duration)
    closed_loop('torque-free', True, args.runs, args.alone, args.loop_duration)
    closed_loop('in orbit', False, args.runs, args.alone, args.adaptive_loop_duration, None)


if __name__ == '__main__':
    main()
