#!/usr/bin/env python3
"""Benchmark of offline log writing (not a test), issue #9.

1. write path, µs per message (messages -> CDR -> chunks -> file), one trajectory written
   three ways in this run: (a) the baseline: MessageBuilder messages serialized one by one
   with rosbags and written with the mcap library's Writer (the path before #9); (b) the same
   messages through BagWriter.write one by one (McapWriter, the live nodes' path); (c)
   write_trajectory (numpy blocks, log/batch.py), without refuel/markers as in (a) and (b);
   (d) the same with a MarkerArray per sample (the default at 1 Hz output). The files of
   (a), (b) and (c) are byte-identical (test_batch_encoding.py).
2. `refuel simulate trmm_100 --out` against the same run without --out (wall time, in
   process), the ratio that matters to a user.

Usage: python bench/bench_log_write.py [--samples N]
"""
import argparse
import io
import tempfile
import time
from pathlib import Path


def trajectory(samples):
    from refuel_ros.simulation import Simulator
    from refuel_ros.scenario import load_scenario
    scenario = load_scenario('trmm_100')
    return scenario, Simulator(scenario).advance(samples / 10.0 - 0.1, 0.1)


def per_message(scenario, tr, library):
    from mcap.writer import CompressionType, Writer
    from refuel_ros.log import types
    from refuel_ros.log.bag import BagWriter
    from refuel_ros.messages import CLOCK, MessageBuilder, output_topics, stamp_ns
    t = scenario.transfer
    builder = MessageBuilder(types.message_classes(), scenario.tank_index(t.source),
                             scenario.tank_index(t.target), tuple(tr.torques))
    topics = output_topics(tr.torques)
    start = time.perf_counter()
    if library:
        out = io.BytesIO()
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile='ros2', library='refuel_ros')
        ids = {}
        for topic, msgtype in topics.items():
            sid = w.register_schema(name=msgtype, encoding='ros2msg',
                                    data=types.schema_text(msgtype).encode())
            ids[topic] = w.register_channel(topic=topic, message_encoding='cdr', schema_id=sid)
        for i in range(len(tr)):
            sample = tr.sample(i)
            ns = stamp_ns(sample.t)
            for topic, msg in [(CLOCK, builder.clock(sample.t))] + builder.messages(sample):
                w.add_message(channel_id=ids[topic], log_time=ns, publish_time=ns, sequence=0,
                              data=types.serialize(msg, topics[topic]))
        w.finish()
    else:
        with tempfile.TemporaryDirectory() as tmp, BagWriter(Path(tmp) / 'b') as bag:
            for topic, msgtype in topics.items():
                bag.add_topic(topic if topic.startswith('/') else '/' + topic, msgtype)
            for i in range(len(tr)):
                sample = tr.sample(i)
                ns = stamp_ns(sample.t)
                for topic, msg in [(CLOCK, builder.clock(sample.t))] + builder.messages(sample):
                    bag.write(topic if topic.startswith('/') else '/' + topic, ns,
                              types.serialize(msg, topics[topic]))
    return (time.perf_counter() - start) / (len(tr) * len(topics)) * 1e6


def batched(scenario, tr, markers_hz):
    """µs per message written (markers, when on, counted as messages too)."""
    from refuel_ros.log import write_trajectory
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        count = write_trajectory(Path(tmp) / 'b', tr, scenario, markers_hz=markers_hz)
        wall = time.perf_counter() - start
    return wall / count * 1e6


def simulate_ratio():
    import contextlib
    from refuel_ros import cli
    times = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (('without --out', []), ('with --out', ['--out', f'{tmp}/log'])):
            start = time.perf_counter()
            with contextlib.redirect_stdout(io.StringIO()), \
                    contextlib.redirect_stderr(io.StringIO()):
                cli.main(['simulate', 'trmm_100', '--rate', '1', *extra])
            times[label] = time.perf_counter() - start
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=20000)
    args = parser.parse_args()
    scenario, tr = trajectory(args.samples)
    print(f'{len(tr)} samples of trmm_100, {len(tr.torques) + 7} topics')
    base = per_message(scenario, tr, library=True)
    live = per_message(scenario, tr, library=False)
    fast = batched(scenario, tr, markers_hz=0.0)
    drawn = batched(scenario, tr, markers_hz=10.0)
    print(f'(a) one by one, mcap library   {base:6.2f} µs/message  1.00')
    print(f'(b) one by one, BagWriter      {live:6.2f} µs/message  {live / base:.2f}')
    print(f'(c) write_trajectory (blocks)  {fast:6.2f} µs/message  {fast / base:.3f}')
    print(f'(d) (c) + refuel/markers each sample (2.8 kB each)  {drawn:6.2f} µs/message')
    times = simulate_ratio()
    a, b = times['without --out'], times['with --out']
    print(f'refuel simulate trmm_100: {a:.2f} s without --out, {b:.2f} s with, ratio '
          f'{b / a:.2f}')


if __name__ == '__main__':
    main()
