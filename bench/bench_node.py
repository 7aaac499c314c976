#!/usr/bin/env python3
"""Benchmark of sim_node over real DDS (not a test). Issue #3's numbers:

1. flat out (real_time_factor 0), every topic published: steps/s with no subscriber, and with
   a subscriber to every topic in another process;
2. real time at 100 Hz and 1 kHz: lateness of each step against its steady-clock schedule;
3. lockstep with an echo controller in another process: latency from publishing state k to
   receiving the torque that answers it, and lockstep steps/s;
4. resident memory after 10 minutes of sim time (60 000 steps at 100 Hz);
5. (issue 10) flat out with slosh in both tanks, against the same scenario without.

Usage: python bench/bench_node.py            (the roles below are its own child processes)
"""
import argparse
import os
import subprocess
import sys
import time

import numpy as np

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402

from geometry_msgs.msg import Vector3Stamped  # noqa: E402

from refuel_ros.messages import output_topics  # noqa: E402
from refuel_ros.ros.sim_node import SimNode  # noqa: E402
from refuel_ros.ros.types import RclpyTypes  # noqa: E402


class TimedSimNode(SimNode):
    """SimNode that records step lateness and lockstep round trips (bench only)."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.lateness = []
        self.published_at = {}
        self.round_trips = []

        torque = self.commands.torque  # the input rule a control_torque message goes to

        def timed(frame_id, vector, stamp):
            sent = self.published_at.pop(stamp, None)
            if sent is not None:
                self.round_trips.append(time.monotonic() - sent)
            return torque(frame_id, vector, stamp)
        self.commands.torque = timed

    def advance(self):
        if self.rtf > 0.0:
            self.lateness.append(time.monotonic() - self._next_due())
        super().advance()
        self.published_at[self.commands.awaiting] = time.monotonic()


def torque_free_scenario():
    """Path of the default scenario with every disturbance source off."""
    import tempfile

    import yaml

    from refuel_ros.scenario import load_scenario
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data['environment'] = {}
    path = os.path.join(tempfile.mkdtemp(), 'torque_free.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump(data, f)
    return path


def slosh_scenario(free):
    """The torque-free scenario with lateral slosh in both tanks (4 slosh axes, issue 10)."""
    import tempfile

    import yaml
    data = yaml.safe_load(open(free))
    data['name'] = 'torque_free_slosh'
    for tank in data['tanks']:
        tank['slosh'] = {'mass_fraction': 0.3, 'frequency_hz': 0.2, 'damping_ratio': 0.01,
                         'axes': ['y', 'z']}
    path = os.path.join(tempfile.mkdtemp(), 'torque_free_slosh.yaml')
    with open(path, 'w') as f:
        yaml.safe_dump(data, f)
    return path


def bare_simulator_rate(scenario='oe_astro_nextsat', steps=20000):
    """Steps/s of the same work without ROS: integrate and compute every output."""
    from refuel_ros.simulation import Simulator
    from refuel_ros.scenario import load_scenario
    sim = Simulator(load_scenario(scenario))
    start = time.monotonic()
    for _ in range(steps):
        sim.step(0.01)
        sim.sample()
    return steps / (time.monotonic() - start)


def rss_mb():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmRSS'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def run_node(steps, node_class=None, **params):
    node = (node_class or TimedSimNode)(
        parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    start_steps = node.steps
    start = time.monotonic()
    while node.steps - start_steps < steps:
        node.spin_once(executor)
    wall = time.monotonic() - start
    executor.shutdown()
    node.destroy_node()
    return node, wall


def wait_for_peer(topic_count, timeout=20.0):
    """Spin a throwaway node until the peer process shows up on the graph."""
    probe = Node('bench_probe')
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if probe.count_subscribers(topic_count) > 0:
            break
        rclpy.spin_once(probe, timeout_sec=0.05)
    probe.destroy_node()


def child(role):
    return subprocess.Popen([sys.executable, __file__, '--role', role], env=os.environ.copy())


def role_subscriber():
    """Subscribe to every output topic and count (another process)."""
    rclpy.init()
    node = Node('bench_subscriber')
    types = RclpyTypes()
    counts = {}
    for topic, msgtype in output_topics(('mass_flow', 'control', 'total')).items():
        counts[topic] = 0
        node.create_subscription(types[msgtype], topic,
                                 lambda m, t=topic: counts.__setitem__(t, counts[t] + 1),
                                 QoSProfile(depth=100))
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        print(f'subscriber received {sum(counts.values())} messages', file=sys.stderr)
        rclpy.try_shutdown()


def role_echo():
    """Answer each angular_velocity sample with a control torque of the same stamp."""
    rclpy.init()
    node = Node('bench_echo')
    pub = node.create_publisher(Vector3Stamped, 'refuel/control_torque', 10)

    def answer(msg):
        out = Vector3Stamped()
        out.header.stamp = msg.header.stamp
        out.header.frame_id = 'stack'
        pub.publish(out)
    node.create_subscription(Vector3Stamped, 'refuel/angular_velocity', answer, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        rclpy.try_shutdown()


def percentiles(values_s):
    v = np.asarray(values_s) * 1e3
    return f'p50 {np.percentile(v, 50):.3f} ms, p99 {np.percentile(v, 99):.3f} ms, ' \
           f'max {v.max():.3f} ms'


def main():
    import domain_coordinator
    with domain_coordinator.domain_id() as domain:
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        rclpy.init()
        quiet = {'status_period_s': 0.0}
        print('| measurement | result |')
        print('|---|---|')
        bare = bare_simulator_rate()
        print(f'| baseline: Simulator.step + sample, no ROS | {bare:.0f} steps/s |')
        _, wall = run_node(20000, real_time_factor=0.0, **quiet)
        print(f'| flat out, all topics, no subscriber | {20000 / wall:.0f} steps/s '
              f'({20000 / wall / bare:.2f}x the baseline) |')
        free = torque_free_scenario()
        free_bare = bare_simulator_rate(free)
        _, free_wall = run_node(20000, real_time_factor=0.0, scenario=free, **quiet)
        print(f'| same, environment off (torque-free oe_astro_nextsat) | '
              f'{20000 / free_wall:.0f} steps/s ({20000 / free_wall / free_bare:.2f}x its '
              f'baseline of {free_bare:.0f}) |')

        slosh = slosh_scenario(free)
        slosh_bare = bare_simulator_rate(slosh)
        _, wall = run_node(20000, real_time_factor=0.0, scenario=slosh, **quiet)
        free_rate = 20000 / free_wall
        print(f'| same, with slosh in both tanks (4 axes, refuel/slosh) | {20000 / wall:.0f} '
              f'steps/s ({20000 / wall / free_rate:.2f}x the node without slosh; '
              f'{20000 / wall / slosh_bare:.2f}x its baseline of {slosh_bare:.0f}) |')

        sub = child('subscriber')
        wait_for_peer('refuel/attitude')
        _, wall = run_node(20000, real_time_factor=0.0, **quiet)
        print(f'| flat out, all topics, subscriber in another process | '
              f'{20000 / wall:.0f} steps/s ({20000 / wall / bare:.2f}x the baseline) |')
        sub.terminate()
        sub.wait()

        for hz, steps in ((100.0, 1000), (1000.0, 5000)):
            node, _ = run_node(steps, real_time_factor=1.0, rate_hz=hz, **quiet)
            print(f'| real time at {hz:g} Hz, step lateness ({steps} steps) | '
                  f'{percentiles(node.lateness)} |')

        echo = child('echo')
        node, wall = run_node(5000, real_time_factor=0.0, lockstep=True, **quiet)
        print(f'| lockstep, echo controller in another process: state -> torque latency | '
              f'{percentiles(node.round_trips)} |')
        print(f'| lockstep throughput | {5000 / wall:.0f} steps/s '
              f'({node.lockstep_timeouts} timeouts) |')
        echo.terminate()
        echo.wait()

        before = rss_mb()
        run_node(60000, real_time_factor=0.0, **quiet)
        print(f'| resident memory after 600 s of sim time (60 000 steps) | {rss_mb():.0f} MB '
              f'(before the run: {before:.0f} MB) |')
        rclpy.try_shutdown()


if __name__ == '__main__':
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--role', choices=('subscriber', 'echo'))
    role = parser.parse_args().role
    {'subscriber': role_subscriber, 'echo': role_echo, None: main}[role]()
