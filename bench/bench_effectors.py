#!/usr/bin/env python3
"""Benchmark of the internal momentum sources (issue 10; not a test).

1. the cost of one RK4 step (dt = 0.01 s, torque-free, as sim_node calls Simulator.step) with
   the off-axis line and with slosh on, as ratios to the same stack without them, all
   measured in this run: the two-tank stack of test_line_momentum.py, and centaur_10 against
   centaur_10_offaxis_line and centaur_10_slosh (environment on);
2. the wall time of the adaptive full centaur_10_slosh run (as `refuel simulate` runs it,
   1 sample/s, with its environment), against centaur_10 in the same run.

Usage: python bench/bench_effectors.py [--repeats N]
"""
import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'test'))

from refuel_ros.runs import default_duration, run_simulation  # noqa: E402
from refuel_ros.simulation import Simulator  # noqa: E402
from refuel_ros.simulation import RTOL  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402
from test_line_momentum import SLOSH, _scenario  # noqa: E402


def step_cost(scenario, steps=3000, dt=0.01):
    """Microseconds per Simulator.step (median of 3 runs of `steps`)."""
    times = []
    for _ in range(3):
        sim = Simulator(scenario)
        start = time.perf_counter()
        for _ in range(steps):
            sim.step(dt)
        times.append((time.perf_counter() - start) / steps * 1e6)
    return statistics.median(times)


def adaptive_wall(name):
    scenario = load_scenario(name)
    sim = Simulator(scenario)
    start = time.perf_counter()
    run_simulation(sim, default_duration(scenario), 1.0, None, RTOL, lambda d, t: None)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    cases = {
        'two-tank, rigid (collinear line)': _scenario(line=(), line_mass=0.0),
        'two-tank, off-axis line': _scenario(),
        'two-tank, slosh in both tanks (4 axes)': _scenario(line=(), line_mass=0.0,
                                                            slosh=SLOSH),
        'two-tank, line + slosh': _scenario(slosh=SLOSH),
        'centaur_10 (environment on)': load_scenario('centaur_10'),
        'centaur_10_offaxis_line': load_scenario('centaur_10_offaxis_line'),
        'centaur_10_slosh': load_scenario('centaur_10_slosh'),
    }
    print('1. RK4 step, dt = 0.01 s (median of 3 x 3000 steps)')
    cost = {name: step_cost(sc) for name, sc in cases.items()}
    base = {'two': cost['two-tank, rigid (collinear line)'],
            'cen': cost['centaur_10 (environment on)']}
    for name, us in cost.items():
        ratio = us / base['two' if name.startswith('two') else 'cen']
        print(f'   {name:42s} {us:8.1f} us/step  {ratio:5.2f}x')
    print('2. adaptive full run (refuel simulate, 1 sample/s, environment on), '
          f'best of {args.repeats}')
    walls = {name: min(adaptive_wall(name) for _ in range(args.repeats))
             for name in ('centaur_10', 'centaur_10_slosh')}
    for name, wall in walls.items():
        print(f'   {name:42s} {wall:8.2f} s  {wall / walls["centaur_10"]:5.2f}x')


if __name__ == '__main__':
    main()
