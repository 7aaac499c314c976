#!/usr/bin/env python3
"""Benchmark (not a test) of the output sample, issue 20: µs per sample of a run's outputs
computed one at a time on floats (``Simulator.sample``, what sim_node does each step) and all
at once on arrays (``simulation/sampling.trajectory``, what offline runs do), in one run.

Usage: python bench/bench_sampling.py
"""
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from refuel_ros.scenario import load_scenario  # noqa: E402
from refuel_ros.simulation import Simulator, sampling  # noqa: E402


def main(samples=2000):
    print('| scenario | one at a time (µs/sample) | all at once (µs/sample) | ratio |')
    print('|---|---|---|---|')
    for name in ('oe_astro_nextsat', 'trmm_100', 'centaur_10'):
        sim = Simulator(load_scenario(name))
        tr = sim.advance(float(samples - 1), 1.0)
        states = np.concatenate([tr.quaternion, tr.omega, tr.transferred[:, None],
                                 tr.position, tr.velocity], axis=1)
        controls = np.zeros((len(tr), 3))
        best_one = best_all = float('inf')
        for _ in range(3):
            start = time.perf_counter()
            for t, y, r in zip(tr.t, states, tr.flow_rate):
                sampling.sample_of(sim, float(t), tuple(map(float, y)), float(r), (0.0,) * 3)
            best_one = min(best_one, (time.perf_counter() - start) / len(tr))
            start = time.perf_counter()
            sampling.trajectory(sim, tr.t, states, tr.flow_rate, controls)
            best_all = min(best_all, (time.perf_counter() - start) / len(tr))
        print(f'| {name} | {best_one * 1e6:.1f} | {best_all * 1e6:.1f} | '
              f'{best_one / best_all:.1f}x |')


if __name__ == '__main__':
    main()
