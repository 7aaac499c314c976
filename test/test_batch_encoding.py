"""The offline writer's numpy path (log/batch.py, messages.message_columns, McapWriter blocks)
against the plain one: MessageBuilder's messages serialized one by one with rosbags and
written with the mcap library's Writer. Same bytes, message by message and file by file."""

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from refuel_ros.simulation import Simulator
from refuel_ros.log import types, write_trajectory
from refuel_ros.log.batch import BatchEncoder
from refuel_ros.log.offline import absolute
from refuel_ros.messages import (
    CLOCK, MessageBuilder, message_columns, output_topics, sensor_topics, stamp_ns)
from refuel_ros.scenario import load_scenario

CASES = ['trmm_100', 'oe_astro_nextsat', 'centaur_10', 'oe_astro_nextsat_gnc']


def _trajectory(name, seconds=20.0):
    scenario = load_scenario(name)
    sim = Simulator(scenario)
    sim.set_control_torque((0.3, -0.2, 0.1))
    if sim.wheel_names:
        sim.set_wheel_torques((0.1, -0.2, 0.05, 0.15))
    return scenario, sim.advance(seconds, 0.1)


def _builder(scenario, tr):
    t = scenario.transfer
    return MessageBuilder(types.message_classes(), scenario.tank_index(t.source),
                          scenario.tank_index(t.target), tuple(tr.torques), tr.slosh_labels,
                          tr.wheel_names)


@pytest.mark.parametrize('name', CASES)
def test_every_message_equals_rosbags_serialization(name):
    scenario, tr = _trajectory(name)
    builder = _builder(scenario, tr)
    topics = output_topics(tr.torques, wheels=bool(tr.wheel_names))
    first = tr.sample(0)
    templates = dict(builder.messages(first), **{CLOCK: builder.clock(first.t)})
    encoded = {topic: BatchEncoder(topics[topic], templates[topic]).encode(len(tr), columns)
               for topic, columns in message_columns(tr, builder.donor, builder.receiver)}
    for i in range(len(tr)):
        sample = tr.sample(i)
        expected = [(CLOCK, builder.clock(sample.t))] + builder.messages(sample)
        for topic, msg in expected:
            assert encoded[topic][i].tobytes() == types.serialize(msg, topics[topic]), \
                (topic, i)


def test_extreme_values_encode_exactly():
    """Non-round numbers, huge and tiny, negative zero: bit patterns survive."""
    msg_type = 'geometry_msgs/msg/Vector3Stamped'
    template = types.message_classes()[msg_type](
        header=types.message_classes()['std_msgs/msg/Header'](
            stamp=types.message_classes()['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
            frame_id='stack'),
        vector=types.message_classes()['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0))
    values = np.array([1e308, -5e-324, -0.0, np.pi, 2.0 ** 52 + 1, -1e-300])
    rows = BatchEncoder(msg_type, template).encode(len(values), {
        'vector.x': values, 'vector.y': values[::-1], 'header.stamp.sec': np.arange(6),
        'header.stamp.nanosec': np.arange(6) * 999_999_999 // 5})
    for i, value in enumerate(values):
        template.vector.x, template.vector.y = value, values[::-1][i]
        template.header.stamp.sec, template.header.stamp.nanosec = i, i * 999_999_999 // 5
        assert rows[i].tobytes() == types.serialize(template, msg_type)


@pytest.mark.parametrize('name', CASES)
def test_the_log_file_equals_one_written_message_by_message(name, tmp_path):
    scenario, tr = _trajectory(name, seconds=300.0)  # 3001 samples: several chunks
    write_trajectory(tmp_path / 'fast', tr, scenario)
    import refuel_ros.log.bag as bag_module
    from refuel_ros.log import mcap_writer
    from refuel_ros.log.bag import BagWriter
    from refuel_ros.log.metadata import qos_profile
    from refuel_ros.log.offline import BLOCK_SAMPLES, _status, live_qos, run_metadata
    from refuel_ros.frames import TF, TF_STATIC, TF_TYPE, FrameBuilder
    from refuel_ros.markers import MARKERS, MARKERS_TYPE, MarkerBuilder
    from refuel_ros.messages import DIAGNOSTICS, DIAGNOSTICS_TYPE

    class LibraryWriter:
        """The mcap library's Writer behind BagWriter's calls (one message at a time)."""

        def __init__(self, stream, chunk_size):
            self.w = Writer(stream, chunk_size=chunk_size, compression=CompressionType.ZSTD)

        def __getattr__(self, name):
            return getattr(self.w, name)

        def add_message(self, channel, t, data, publish, sequence):
            self.w.add_message(channel_id=channel, log_time=t, data=data,
                               publish_time=publish, sequence=sequence)

        def register_schema(self, name, encoding, data):
            return self.w.register_schema(name=name, encoding=encoding, data=data)
    bag_module.McapWriter, saved = LibraryWriter, bag_module.McapWriter
    try:
        builder = _builder(scenario, tr)
        topics = output_topics(tr.torques, wheels=bool(tr.wheel_names))
        with BagWriter(tmp_path / 'plain' / 'fast', run_metadata(scenario)) as bag:
            for topic, msgtype in dict(topics, **sensor_topics(scenario.sensors)).items():
                bag.add_topic(absolute(topic), msgtype, qos=live_qos())
            bag.add_topic('/' + MARKERS, MARKERS_TYPE, qos=live_qos())
            bag.add_topic(DIAGNOSTICS, DIAGNOSTICS_TYPE, qos=[qos_profile(depth=10)])
            bag.add_topic(TF, TF_TYPE, qos=[qos_profile(depth=100)])
            bag.add_topic(TF_STATIC, TF_TYPE, qos=[qos_profile(transient_local=True, depth=1)])
            picture = MarkerBuilder(types.message_classes(), scenario)
            frames = FrameBuilder(types.message_classes(), scenario)
            bag.write(TF_STATIC, 0, types.serialize(frames.static(0.0), TF_TYPE))
            for start in range(0, len(tr), BLOCK_SAMPLES):  # markers after each block
                block = range(start, min(start + BLOCK_SAMPLES, len(tr)))
                for i in block:
                    sample = tr.sample(i)
                    ns = stamp_ns(sample.t)
                    bag.write(CLOCK, ns, types.serialize(builder.clock(sample.t),
                                                         topics[CLOCK]))
                    for topic, msg in builder.messages(sample):
                        bag.write(absolute(topic), ns, types.serialize(msg, topics[topic]))
                for i in block:  # a status each whole second of sim time, and the last
                    sample = tr.sample(i)
                    if i % 10 == 0 or i == len(tr) - 1:
                        bag.write(DIAGNOSTICS, stamp_ns(sample.t), types.serialize(
                            _status(builder, scenario, sample, ()), DIAGNOSTICS_TYPE))
                for i in block:  # 0.1 s samples, markers and /tf at 10 Hz: every one
                    sample = tr.sample(i)
                    bag.write('/' + MARKERS, stamp_ns(sample.t),
                              types.serialize(picture.markers(sample), MARKERS_TYPE))
                    bag.write(TF, stamp_ns(sample.t),
                              types.serialize(frames.transforms(sample), TF_TYPE))
    finally:
        bag_module.McapWriter = saved
    assert mcap_writer.McapWriter is saved
    fast = (tmp_path / 'fast' / 'fast_0.mcap').read_bytes()
    plain = (tmp_path / 'plain' / 'fast' / 'fast_0.mcap').read_bytes()
    assert fast == plain
    with open(tmp_path / 'fast' / 'fast_0.mcap', 'rb') as f:
        assert make_reader(f).get_summary().statistics.chunk_count > 1
    assert yaml.safe_load((tmp_path / 'fast' / 'metadata.yaml').read_text()) == \
        yaml.safe_load((tmp_path / 'plain' / 'fast' / 'metadata.yaml').read_text())
