#!/usr/bin/env python3
"""Benchmark of the attitude hardware and the GNC loop over real DDS (issue 11; not a test).

1. sim_node flat out (real_time_factor 0) with four reaction wheels, an IMU at 100 Hz and a
   star tracker at 5 Hz (oe_astro_nextsat_gnc without its thrusters), against the same stack
   without them (oe_astro_nextsat), measured in the same run; with the environment and
   torque-free; then with the twelve thrusters too (the open system's coupled path);
2. lockstep with pd_controller in another process (actuator wheels, feedback sensors; and
   torque, truth): latency from publishing step k to receiving the command stamped k, and
   lockstep steps/s.

Usage: python bench/bench_gnc.py
"""
import os
import shutil
import subprocess
import sys
import tempfile
import time

import yaml

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402

import bench_node  # noqa: E402  (beside this file)
from bench_node import percentiles  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402

STEPS = 10000


class TimedSimNode(bench_node.TimedSimNode):
    """bench_node's timed node, timing the wheel and thruster commands' answers too."""

    def _answered(self, msg):
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        sent = self.published_at.pop(ns, None)
        if sent is not None:
            self.round_trips.append(time.monotonic() - sent)

    def _on_wheel_cmd(self, msg):
        self._answered(msg)
        super()._on_wheel_cmd(msg)

    def _on_thruster_cmd(self, msg):
        self._answered(msg)
        super()._on_thruster_cmd(msg)


def variant(name, torque_free=False, thrusters=True):
    """Path of a built-in scenario with its environment off and/or without its thrusters."""
    data = yaml.safe_load(open(load_scenario(name).source))
    if torque_free:
        data['environment'] = {}
    if not thrusters:
        data['actuators'].pop('thrusters', None)
    data['name'] = f'{name}_{int(torque_free)}{int(thrusters)}'
    path = os.path.join(tempfile.mkdtemp(), data['name'] + '.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump(data, f)
    return path


def run_node(steps, **params):
    params.setdefault('status_period_s', 0.0)
    params.setdefault('name_check_s', 0.0)
    node, wall = bench_node.run_node(steps, node_class=TimedSimNode, **params)
    return node, steps / wall


def controller(scenario, actuator, feedback):
    exe = shutil.which('pd_controller', path=os.path.dirname(sys.executable))
    return subprocess.Popen([exe, '--ros-args', '-p', f'scenario:={scenario}', '-p',
                             f'actuator:={actuator}', '-p', f'feedback:={feedback}',
                             '-p', 'period_s:=0.01', '--log-level', 'warn'],
                            env=os.environ.copy())


def main():
    import domain_coordinator
    with domain_coordinator.domain_id() as domain:
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        rclpy.init()
        print('| measurement | result |')
        print('|---|---|')
        gnc = 'oe_astro_nextsat_gnc'
        for label, free in (('mission environment', False), ('torque-free', True)):
            base = variant('oe_astro_nextsat', free) if free else 'oe_astro_nextsat'
            _, bare = run_node(STEPS, scenario=base, real_time_factor=0.0)
            _, full = run_node(STEPS, scenario=variant(gnc, free, thrusters=False),
                               real_time_factor=0.0)
            _, rcs = run_node(STEPS, scenario=variant(gnc, free), real_time_factor=0.0)
            print(f'| flat out, {label}: without / with 4 wheels, IMU 100 Hz, star tracker '
                  f'5 Hz / and 12 thrusters | {bare:.0f} / {full:.0f} / {rcs:.0f} steps/s '
                  f'({full / bare:.2f}x, {rcs / bare:.2f}x) |')
        for actuator, feedback in (('wheels', 'sensors'), ('thrusters', 'truth'),
                                   ('torque', 'truth')):
            proc = controller('oe_astro_nextsat_gnc', actuator, feedback)
            try:
                node, rate = run_node(5000, scenario='oe_astro_nextsat_gnc',
                                      real_time_factor=0.0, lockstep=True,
                                      lockstep_timeout_s=10.0)
            finally:
                proc.terminate()
                proc.wait()
            print(f'| lockstep, pd_controller in another process ({actuator}, {feedback}): '
                  f'state -> command | {percentiles(node.round_trips[1:])}; {rate:.0f} '
                  f'steps/s, {node.lockstep_timeouts} timeouts |')
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
