#!/usr/bin/env python3
"""Benchmark of the moving-structure parts (issue 23; not a test).

1. One RK4 step (dt = 0.01 s, as sim_node calls Simulator.step) of each part's scenario
   against the same stack rigid, interleaved in this run, CPU time: trmm_100_arrays_flex
   (two hinged wings) against trmm_100_arrays, in orbit with their environment and
   torque-free.
2. sim_node flat out (real_time_factor 0, every topic, no subscriber) on each part's
   scenario, against the rigid one, over real DDS.

Usage: python bench/bench_structure.py [--steps N] [--no-node]
"""
import argparse
import os
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))

from refuel_ros.scenario import load_scenario, scenario_from_dict  # noqa: E402
from refuel_ros.scenario.loader import scenario_data  # noqa: E402
from refuel_ros.simulation import Simulator  # noqa: E402

PAIRS = [('hinged panels', 'trmm_100_arrays_flex', 'trmm_100_arrays')]


def torque_free(name):
    data = scenario_data(open(load_scenario(name).source).read())
    data.pop('orbit')
    data.pop('environment')
    data['attitude'] = {'frame': 'eci', 'angular_velocity': [0.0, 0.01, 0.005]}
    return scenario_from_dict(data)


def step_cost(scenario, steps):
    """CPU µs per Simulator.step(0.01)."""
    sim = Simulator(scenario)
    start = time.process_time()
    for _ in range(steps):
        sim.step(0.01)
    return (time.process_time() - start) / steps * 1e6


def interleaved(part, rigid, steps, rounds=3):
    """Medians of (part µs, rigid µs, ratio) over rounds run one after the other."""
    a, b = [], []
    for _ in range(rounds):
        a.append(step_cost(part, steps))
        b.append(step_cost(rigid, steps))
    ratios = [x / y for x, y in zip(a, b)]
    return statistics.median(a), statistics.median(b), statistics.median(ratios)


def node_rates(steps):
    """{scenario: steps/s} of sim_node flat out, every scenario of PAIRS."""
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    import domain_coordinator
    import rclpy
    from bench_node import run_node
    out = {}
    with domain_coordinator.domain_id() as domain:
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        rclpy.init()
        for _, part, rigid in PAIRS:
            for name in (rigid, part):
                _, wall = run_node(steps, real_time_factor=0.0, scenario=name,
                                   status_period_s=0.0)
                out[name] = steps / wall
        rclpy.try_shutdown()
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--steps', type=int, default=2000)
    parser.add_argument('--no-node', action='store_true', help='skip the sim_node rows')
    args = parser.parse_args()
    print('| part | case | part µs/step | rigid µs/step | ratio |')
    print('|---|---|---|---|---|')
    for label, part, rigid in PAIRS:
        for case, build in (('in orbit, environment on', load_scenario),
                            ('torque-free', torque_free)):
            a, b, r = interleaved(build(part), build(rigid), args.steps)
            print(f'| {label} ({part}) | {case} | {a:.0f} | {b:.0f} | {r:.2f}x |')
    if args.no_node:
        return
    rates = node_rates(10 * args.steps)
    print()
    print('| sim_node flat out, all topics, no subscriber | steps/s | against the rigid |')
    print('|---|---|---|')
    for _, part, rigid in PAIRS:
        print(f'| {rigid} | {rates[rigid]:.0f} | |')
        print(f'| {part} | {rates[part]:.0f} | {rates[part] / rates[rigid]:.2f}x |')


if __name__ == '__main__':
    main()
