#!/usr/bin/env python3
"""The thesis's claim in control effort (issue 11; a study script, not a test): does the
transfer lower the effort the example controller spends stabilising the stack?

For each mission case and each way of actuating it, the same closed loop (``refuel simulate
--controller pd``, RK4 at 0.1 s, control at 10 Hz, the scenario's default duration: the
transfer plus 10 %) runs with the scenario's transfer and with its flow set to 0, and the
effort figures (and the rate |ω| left at the end) are printed side by side with their ratio.

Usage: python bench/effort_transfer.py [--torque-free] [--kp KP] [--ideal] [SCENARIO ...]
(default: oe_astro_nextsat_gnc). A scenario without wheels, thrusters or sensors runs with the
ideal torque and the truth only, as every scenario does with --ideal. --torque-free switches
the environment off; --kp 0 makes the controller a pure rate damper.
"""
import argparse
import sys
import time

import numpy as np
import yaml

from refuel_ros.simulation import Simulator
from refuel_ros.runs import default_duration, simulate
from refuel_ros.scenario import load_scenario, parse_scenario

WAYS = (('torque', 'truth'), ('wheels', 'sensors'), ('thrusters', 'truth'))


def variant(scenario, **changes):
    """The scenario with transfer keys or the environment replaced."""
    data = yaml.safe_load(scenario.text)
    for key, value in changes.items():
        if key == 'environment':
            data['environment'] = value
        else:
            data['transfer'][key] = value
    return parse_scenario(yaml.safe_dump(data), f'{scenario.name} variant')


def effort(scenario, actuator, feedback, duration, kp):
    loop = {'controller': 'pd', 'actuator': actuator, 'feedback': feedback, 'kp': kp,
            'kd': 200.0, 'k_null': 0.1, 'control_hz': 10.0, 'max_control_torque': 10.0}
    sim = Simulator(scenario)
    run = simulate(sim, duration, 1.0, 0.1, 1e-11, lambda d, t: None, loop)
    values = run.effort.values(wheels=actuator == 'wheels', thrusters=actuator == 'thrusters')
    values['final_rate_rad_s'] = float(np.linalg.norm(run.trajectory.omega[-1]))
    return values


def usable(scenario, actuator, feedback):
    return not ((actuator == 'wheels' and not scenario.wheels)
                or (actuator == 'thrusters' and not scenario.rcs)
                or (feedback == 'sensors' and scenario.sensors.star_tracker is None))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('scenarios', nargs='*', default=['oe_astro_nextsat_gnc'])
    parser.add_argument('--torque-free', action='store_true')
    parser.add_argument('--ideal', action='store_true')
    parser.add_argument('--kp', type=float, default=2.0)
    args = parser.parse_args()
    print(f'environment {"off" if args.torque_free else "on"}, kp {args.kp:g}, kd 200')
    print('| scenario | actuator, feedback | figure | with transfer | without | ratio |')
    print('|---|---|---|---|---|---|')
    for name in args.scenarios:
        scenario = load_scenario(name)
        duration = default_duration(scenario)
        if args.torque_free:
            scenario = variant(scenario, environment={})
        still = variant(scenario, rate=0.0, min_rate=0.0)
        for actuator, feedback in WAYS[:1] if args.ideal else WAYS:
            if not usable(scenario, actuator, feedback):
                continue
            start = time.monotonic()
            moving = effort(scenario, actuator, feedback, duration, args.kp)
            fixed = effort(still, actuator, feedback, duration, args.kp)
            for key, value in moving.items():
                ratio = value / fixed[key] if fixed[key] else float('nan')
                print(f'| {name} ({duration:.0f} s) | {actuator}, {feedback} | {key} | '
                      f'{value:.6g} | {fixed[key]:.6g} | {ratio:.6f} |')
            print(f'{name} {actuator}: {time.monotonic() - start:.0f} s wall', file=sys.stderr)


if __name__ == '__main__':
    main()
