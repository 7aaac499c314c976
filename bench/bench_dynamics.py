#!/usr/bin/env python3
"""Benchmark of the dynamics core (not a test): sim-seconds per wall-second.

Cases (issue #2):
1. fixed-step RK4, dt = 0.01 s, 300 s: 1 kg hub (J = 1 kg m²) with point tanks at x = ±2 m,
   800 kg -> 200 kg at 1 kg/s (the PHYSICS.md §6.1 Basilisk comparison case), through
   Simulator.step() as sim_node calls it;
2. the same equations as a naive NumPy RK4 (small arrays, np.linalg.solve, mass properties
   re-summed and İ by finite difference in every derivative): the baseline, same run;
3. adaptive DOP853 at the default rtol 1e-11, torque-free (no orbit), the full trmm_100
   transfer (17 800 s).

Usage: python bench/bench_dynamics.py [--repeats N]
"""
import argparse
import dataclasses
import pathlib
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test'))

from helpers import two_tank  # noqa: E402
from refuel_ros.simulation import Simulator  # noqa: E402
from refuel_ros.dynamics.mass import combine  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402


def fixed_step(duration=300.0, dt=0.01):
    sim = Simulator(two_tank(rate=1.0, amount=300.0))
    start = time.perf_counter()
    for _ in range(int(round(duration / dt))):
        sim.step(dt)
    return time.perf_counter() - start, sim.omega[1]


def naive_numpy(duration=300.0, dt=0.01):
    """What a first NumPy version looks like: arrays everywhere, nothing precomputed."""
    positions = np.array([[0.0, 0, 0], [-2.0, 0, 0], [2.0, 0, 0]])
    inertias = np.array([np.eye(3), np.zeros((3, 3)), np.zeros((3, 3))])

    def inertia(x):
        return combine(np.array([1.0, 800.0 - x, 200.0 + x]), positions, inertias).inertia

    def deriv(y):
        q, w, x = y[:4], y[4:7], y[7]
        big_i = inertia(x)
        i_dot = (inertia(x + 1e-3) - inertia(x - 1e-3)) / 2e-3
        w_dot = np.linalg.solve(big_i, -i_dot @ w - np.cross(w, big_i @ w))
        q_dot = 0.5 * np.concatenate(([-q[1:] @ w], q[0] * w + np.cross(q[1:], w)))
        return np.concatenate((q_dot, w_dot, [1.0]))

    y = np.array([1.0, 0, 0, 0, 0, 0.01, 0, 0])
    start = time.perf_counter()
    for _ in range(int(round(duration / dt))):
        k1 = deriv(y)
        k2 = deriv(y + 0.5 * dt * k1)
        k3 = deriv(y + 0.5 * dt * k2)
        k4 = deriv(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[:4] /= np.linalg.norm(y[:4])
    return time.perf_counter() - start, y[5]


def adaptive_trmm():
    """The full trmm_100 transfer without its orbit and environment, default tolerances."""
    scenario = load_scenario('trmm_100')
    scenario = dataclasses.replace(scenario, orbit=None, environment=type(
        scenario.environment)(), attitude=dataclasses.replace(scenario.attitude, frame='eci'))
    sim = Simulator(scenario)
    start = time.perf_counter()
    tr = sim.advance(17800.0, 17800.0)
    return time.perf_counter() - start, tr


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    exact = 0.01 * 2562.438561438562 / 4001.0000000000005  # ω_y(300) closed form

    fast = [fixed_step() for _ in range(args.repeats)]
    walls = [w for w, _ in fast]
    naive_wall, naive_w = naive_numpy(duration=30.0)  # 60x slower: run 30 s and scale
    naive_rate = 30.0 / naive_wall
    adaptive = [adaptive_trmm() for _ in range(args.repeats)]
    adaptive_walls = [w for w, _ in adaptive]
    tr = adaptive[0][1]

    best, median = 300.0 / min(walls), 300.0 / statistics.median(walls)
    print('| case | wall (best / median) | sim-s per wall-s (best / median) | ratio |')
    print('|---|---|---|---|')
    print(f'| RK4 dt=0.01, Simulator.step, 300 s | {min(walls):.3f} s / '
          f'{statistics.median(walls):.3f} s | {best:.0f} / {median:.0f} | '
          f'{median / naive_rate:.0f}x the naive baseline |')
    print(f'| naive NumPy RK4 (baseline), 30 s | {naive_wall:.3f} s | {naive_rate:.1f} | 1x |')
    print(f'| DOP853 rtol 1e-11, torque-free trmm_100 full transfer (17 800 s) | '
          f'{min(adaptive_walls):.3f} s'
          f' / {statistics.median(adaptive_walls):.3f} s | '
          f'{17800 / min(adaptive_walls):.0f} / {17800 / statistics.median(adaptive_walls):.0f}'
          ' | |')
    print()
    print(f'RK4 ω_y(300) = {fast[0][1]:.10f} rad/s, closed form {exact:.10f} '
          f'(rel. error {abs(fast[0][1] / exact - 1):.1e})')
    print(f'naive ω_y(30) = {naive_w:.10f} rad/s')
    print(f'trmm_100 ω(T)/ω(0) = {np.linalg.norm(tr.omega[-1]) / np.linalg.norm(tr.omega[0]):.6f}'
          ' (PHYSICS.md §5.2: 0.903)')


if __name__ == '__main__':
    main()
