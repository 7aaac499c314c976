#!/usr/bin/env python3
"""Benchmark of the environment models (not a test), issue #4:

1. cost of one evaluation of each disturbance source and of all of them (what every integrator
   stage pays), on oe_astro_nextsat (11 facets) and centaur_0p5 (26 facets);
2. fixed-step RK4 cost per step with the environment on, against the same scenario with it
   off, measured in the same run;
3. adaptive DOP853 (rtol 1e-10) over the full centaur_0p5 transfer (33 600 s) with every source
   on: wall time and sim-s per wall-s (target: under 5 s);
4. the same formulas over a batch (issue 20): per-run cost of one evaluation of every source
   for N runs at once (``Environment.stacked``), against one run alone, in the same run.

Usage: python bench/bench_environment.py
"""
import pathlib
import sys
import time
import timeit

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test'))

from helpers import mission  # noqa: E402
from refuel_ros.simulation import Simulator  # noqa: E402
from refuel_ros.dynamics.rotation import quat_rows  # noqa: E402
from refuel_ros.environment.model import SOURCES, Environment  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402


def per_source(name, repeats=5000):
    sim = Simulator(load_scenario(name))
    env = sim.environment
    env.dipole = (0.0, 10.0, 0.0)  # A·m²: the mission files carry none (issue 10's magnetic)
    s = sim._state
    args = (0.0, s[8:11], s[11:14], quat_rows(s[:4]), sim.sample().inertia, (0.0, 0.0, 0.0))
    out = {}
    for source in SOURCES + ('all',):  # the mission files have no thrusters: plume is ~free
        env.sources = SOURCES if source == 'all' else (source,)
        out[source] = timeit.timeit(lambda: env.evaluate(*args), number=repeats) / repeats
    return out, len(env.facets)


def step_cost(scenario, steps=2000):
    sim = Simulator(scenario)
    start = time.perf_counter()
    for _ in range(steps):
        sim.step(0.01)
    return (time.perf_counter() - start) / steps


def batch_cost(repeats=200):
    """µs per run of one all-source evaluation for batches of N runs, and alone."""
    import numpy as np
    from test_environment_batch import RUNS, _columns, _states, _variants
    rng = np.random.default_rng(1)
    envs = [Simulator(s).environment for s in _variants('conical', rng)]
    states = _states(envs, rng, 0.0)
    alone = timeit.timeit(lambda: envs[0].evaluate(0.0, *states[0]), number=repeats) / repeats
    out = {}
    for n in (1, 16, 256):
        picks = [i % RUNS for i in range(n)]
        stacked = Environment.stacked([envs[i] for i in picks])
        columns = [_columns([states[i][k] for i in picks]) for k in range(5)]
        t = timeit.timeit(lambda: stacked.evaluate(0.0, *columns), number=repeats // 4)
        out[n] = t / (repeats // 4) / n
    return alone, out


def main():
    print('| evaluation (µs) | ' + ' | '.join(SOURCES) + ' | all |')
    print('|---|' + '---|' * (len(SOURCES) + 1))
    for name in ('oe_astro_nextsat', 'centaur_0p5'):
        costs, facets = per_source(name)
        print(f'| {name} ({facets} facets) | '
              + ' | '.join(f'{costs[s] * 1e6:.1f}' for s in SOURCES + ('all',)) + ' |')
    print()
    on = step_cost(load_scenario('oe_astro_nextsat'))
    off = step_cost(mission('oe_astro_nextsat'))
    print(f'RK4 step, oe_astro_nextsat: {on * 1e6:.0f} µs with gravity gradient + drag + SRP, '
          f'{off * 1e6:.0f} µs with the environment off (orbit still integrated): '
          f'{on / off:.2f}x')
    walls = []
    for _ in range(3):
        sim = Simulator(load_scenario('centaur_0p5'))
        start = time.perf_counter()
        tr = sim.advance(33600.0, 600.0, rtol=1e-10)
        walls.append(time.perf_counter() - start)
    print(f'centaur_0p5 full transfer, DOP853 rtol 1e-10, all sources: best {min(walls):.2f} s, '
          f'median {sorted(walls)[1]:.2f} s ({33600 / min(walls):.0f} sim-s per wall-s); '
          f'transferred {tr.transferred[-1]:.1f} kg')
    alone, batch = batch_cost()
    print(f'one evaluation of all five sources (oe_astro_nextsat, conical shadow, a plume): '
          f'{alone * 1e6:.1f} µs alone; per run in a batch of ' + ', '.join(
              f'{n}: {c * 1e6:.1f} µs ({alone / c:.1f}x)' for n, c in batch.items()))


if __name__ == '__main__':
    main()
