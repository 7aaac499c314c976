#!/usr/bin/env python3
"""The thesis's claim in control effort (issue 11; a study script, not a test): does the
transfer lower the effort the example controller spends stabilising the stack?

For each mission case with attitude hardware, and each way of actuating it, the same closed
loop (``refuel simulate --controller pd``, RK4 at 0.1 s, control at 10 Hz, the scenario's
default duration: the transfer plus 10 %) runs with the scenario's transfer and with its flow
set to 0, and prints the effort figures side by side, with their ratio.

Usage: python bench/effort_transfer.py [SCENARIO ...]   (default: oe_astro_nextsat_gnc)
"""
import sys
import time

import yaml

from refuel_ros.dynamics import Simulator
from refuel_ros.runs import default_duration, simulate
from refuel_ros.scenario import load_scenario, parse_scenario

WAYS = (('torque', 'truth'), ('wheels', 'sensors'), ('thrusters', 'truth'))


def without_transfer(scenario):
    data = yaml.safe_load(scenario.text)
    data['transfer']['rate'] = 0.0
    data['transfer']['min_rate'] = 0.0
    return parse_scenario(yaml.safe_dump(data), f'{scenario.name} without transfer')


def effort(scenario, actuator, feedback, duration):
    loop = {'controller': 'pd', 'actuator': actuator, 'feedback': feedback, 'kp': 2.0,
            'kd': 200.0, 'k_null': 0.1, 'control_hz': 10.0, 'max_control_torque': 10.0}
    sim = Simulator(scenario)
    run = simulate(sim, duration, 1.0, 0.1, 1e-11, lambda d, t: None, loop)
    return run.effort.values(wheels=sim.wheels is not None, thrusters=sim.rcs is not None)


def main(names):
    print('| scenario | actuator, feedback | figure | with transfer | without | ratio |')
    print('|---|---|---|---|---|---|')
    for name in names:
        scenario = load_scenario(name)
        duration = default_duration(scenario)
        for actuator, feedback in WAYS:
            start = time.monotonic()
            with_t = effort(scenario, actuator, feedback, duration)
            without = effort(without_transfer(scenario), actuator, feedback, duration)
            for key, value in with_t.items():
                if key in ('propellant_kg', 'firings') and actuator != 'thrusters':
                    continue
                if key in ('peak_wheel_momentum_nms', 'wheel_energy_j') and \
                        actuator != 'wheels':
                    continue
                ratio = value / without[key] if without[key] else float('nan')
                print(f'| {name} ({duration:.0f} s) | {actuator}, {feedback} | {key} | '
                      f'{value:.6g} | {without[key]:.6g} | {ratio:.6f} |')
            print(f'<!-- {actuator}: {time.monotonic() - start:.0f} s wall -->',
                  file=sys.stderr)


if __name__ == '__main__':
    main(sys.argv[1:] or ['oe_astro_nextsat_gnc'])
