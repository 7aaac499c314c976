#!/usr/bin/env python3
"""Benchmark of recorder_node and replay_node (not a test), issue #5:

1. recorder throughput: sim_node (torque-free default scenario, every topic) publishes at
   increasing step rates for 10 s of wall time; recorder_node in another process records it.
   Loss = messages published − messages in the log; CPU = recorder's user+system time / wall;
2. log size: bytes per message with zstd chunks against the raw CDR bytes;
3. replay timing: replay_node publishes a 5 Hz log at 10x; p99 |actual − scheduled|.

Usage: python bench/bench_recorder.py
"""
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
BIN = Path(sys.executable).parent


def cpu_seconds(pid):
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def torque_free(tmp):
    from refuel_ros.scenario import load_scenario
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data['environment'] = {}
    path = Path(tmp) / 'free.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def record_once(tmp, steps_per_s, wall_s=10.0):
    from refuel_ros.log import BagReader
    log = Path(tmp) / f'rec_{steps_per_s}'
    rec = subprocess.Popen([BIN / 'recorder_node', '--ros-args', '-p', f'output:={log}',
                            '-p', 'discovery_period_s:=0.1', '-p', 'status_period_s:=0.0'],
                           stderr=subprocess.DEVNULL)
    time.sleep(1.0)  # let the recorder come up before the publisher (bench, not a test)
    duration = steps_per_s * wall_s / 100.0  # sim seconds at 100 Hz
    sim = subprocess.Popen([BIN / 'sim_node', '--ros-args',
                            '-p', f'scenario:={torque_free(tmp)}',
                            '-p', f'real_time_factor:={steps_per_s / 100.0}',
                            '-p', f'duration_s:={duration}', '-p', 'status_period_s:=0.0',
                            '-p', 'lockstep:=false'], stderr=subprocess.DEVNULL)
    cpu0, t0 = cpu_seconds(rec.pid), time.monotonic()
    sim.wait(timeout=wall_s * 5 + 60)
    time.sleep(1.0)  # drain
    cpu = (cpu_seconds(rec.pid) - cpu0) / (time.monotonic() - t0)
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=60)
    bag = BagReader(log)
    lost = 0
    stamps = {}
    for topic, _, msg in bag.messages():  # loss counted between each topic's first and last
        header = getattr(msg, 'header', None) or getattr(msg, 'clock', None)
        if header is not None and topic != '/diagnostics':
            t = header.stamp if hasattr(header, 'stamp') else header
            stamps.setdefault(topic, set()).add(t.sec * 1_000_000_000 + t.nanosec)
    for got in stamps.values():
        expected = round((max(got) - min(got)) / 10_000_000) + 1
        lost += expected - len(got)
    raw = sum(len(d) for _, _, d in bag.raw_messages())
    size = sum(p.stat().st_size for p in log.glob('*.mcap'))
    total = sum(n for t, n in bag.counts.items() if t != '/diagnostics')
    return steps_per_s, total / wall_s, lost, cpu, size / max(total, 1), raw / max(total, 1)


def replay_timing(tmp):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from refuel_ros.cli import main as cli
    from refuel_ros.ros.replay_node import ReplayNode
    log = Path(tmp) / 'replay_src'
    cli(['simulate', 'oe_astro_nextsat', '--duration', '200', '--rate', '5', '--out', str(log)])
    rclpy.init()
    node = ReplayNode(parameter_overrides=[Parameter('log', value=str(log)),
                                           Parameter('rate', value=10.0)])
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    while not node.done:
        executor.spin_once(timeout_sec=min(node.tick(), 0.05))
    lateness = np.abs(np.array(node.lateness)) * 1e3
    node.destroy_node()
    rclpy.try_shutdown()
    return len(lateness), np.percentile(lateness, 50), np.percentile(lateness, 99), lateness.max()


def main():
    import domain_coordinator
    with domain_coordinator.domain_id() as domain, tempfile.TemporaryDirectory() as tmp:
        os.environ['ROS_DOMAIN_ID'] = str(domain)
        print('| publisher steps/s | recorded msg/s | lost | recorder CPU | bytes/msg (zstd) '
              '| raw CDR bytes/msg |')
        print('|---|---|---|---|---|---|')
        for steps in (500, 1000, 2000, 3000):
            s, rate, lost, cpu, stored, raw = record_once(tmp, steps)
            print(f'| {s} | {rate:.0f} | {lost} | {cpu * 100:.0f} % | {stored:.1f} | {raw:.1f} |')
        n, p50, p99, worst = replay_timing(tmp)
        print(f'\nreplay at 10x of a 5 Hz log ({n} messages): |actual - scheduled| '
              f'p50 {p50:.3f} ms, p99 {p99:.3f} ms, max {worst:.3f} ms')


if __name__ == '__main__':
    main()
