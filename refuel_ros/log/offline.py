"""Write a simulated Trajectory as a log with the topics, types and QoS of a live sim_node,
with /tf and /tf_static (frames.py) that sim_node publishes where tf2_msgs is installed."""
import numpy as np

from .. import __version__
from ..errors import RefuelError
from ..messages import (
    CLOCK, DIAGNOSTICS, DIAGNOSTICS_TYPE, MessageBuilder, Unwrap, flow_status, message_columns,
    output_topics, sensor_topics, stamp_ns, stamps_ns)
from ..sensors.suite import SensorSuite
from ..frames import TF, TF_STATIC, TF_TYPE, FrameBuilder
from ..markers import MARKERS, MARKERS_TYPE, MarkerBuilder
from . import types
from .bag import BagWriter
from .metadata import qos_profile
from .batch import BatchEncoder

BLOCK_SAMPLES = 2000  # samples encoded at once: large enough to amortise, small for memory
STATE_DEPTH = 1000  # sim_node's default state_depth: the QoS a live run offers
MARKERS_HZ = 10.0  # sim_node's default markers_hz (offline: per second of sim time)
DIAGNOSTICS_HZ = 1.0  # sim_node reports once a second: offline, once a second of sim time


def live_qos():
    """What sim_node offers on its state topics and /clock (defaults), as rosbag2 records it."""
    return [qos_profile(reliable=True, transient_local=False, depth=STATE_DEPTH)]


def absolute(topic):
    """Topic name as recorded from a node in the root namespace."""
    return topic if topic.startswith('/') else '/' + topic


def run_metadata(scenario, **info):
    """The `refuel_ros` metadata record: scenario YAML plus run settings as strings."""
    meta = {'scenario': scenario.text, 'scenario_name': scenario.name,
            'refuel_ros_version': __version__}
    meta.update({k: str(v) for k, v in info.items()})
    return meta


def write_trajectory(path, trajectory, scenario, progress=None, events=(),
                     markers_hz=MARKERS_HZ, readings=(), **info):
    """Write every sample of trajectory to a new log directory path; returns message count.

    readings: the sensors' readings of the run (runs.Run.readings), written as refuel/imu and
    refuel/star_tracker at their stamps, as sim_node publishes them.
    progress(i, n), if given, is called as samples are written. info goes to the run metadata.
    events, the simulator's (t, reason) flow stops, go into the /diagnostics statuses, one
    per second of sim time (DIAGNOSTICS_HZ) and one at the last sample, as sim_node's.
    refuel/markers are written for the samples that start a new 1/markers_hz interval of sim
    time (every sample at the default 1 Hz output).
    Messages are encoded a block of samples at a time (log/batch.py), as bytes equal to
    MessageBuilder's messages serialized one by one.
    """
    tr = scenario.transfer
    donor, receiver = scenario.tank_index(tr.source), scenario.tank_index(tr.target)
    builder = MessageBuilder(types.message_classes(), donor, receiver,
                             tuple(trajectory.torques), trajectory.slosh_labels,
                             trajectory.wheel_names, trajectory.panel_names)
    topics = output_topics(trajectory.torques, bool(trajectory.slosh_labels),
                           bool(trajectory.wheel_names), bool(trajectory.panel_names))
    sensors = sensor_topics(scenario.sensors)
    suite = SensorSuite(scenario.sensors)
    pending = list(readings)
    n = len(trajectory)
    if n == 0:
        raise RefuelError('nothing to write: the trajectory has no samples')
    first = trajectory.sample(0)
    templates = dict(builder.messages(first), **{CLOCK: builder.clock(first.t)})
    encoders = {topic: BatchEncoder(topics[topic], templates[topic]) for topic in topics}
    picture = MarkerBuilder(types.message_classes(), scenario)
    encoders[MARKERS] = BatchEncoder(MARKERS_TYPE, picture.markers(first))
    frames = FrameBuilder(types.message_classes(), scenario)
    encoders[TF] = BatchEncoder(TF_TYPE, frames.transforms(first))
    marked = _marker_samples(trajectory.t, markers_hz)
    reported = _marker_samples(trajectory.t, DIAGNOSTICS_HZ)
    reported[-1] = True  # the closing status
    count = 0
    unwrap = Unwrap()  # refuel/euler_321 continuous from block to block
    with BagWriter(path, run_metadata(scenario, **info)) as bag:
        for topic, msgtype in list(topics.items()) + list(sensors.items()):
            bag.add_topic(absolute(topic), msgtype, qos=live_qos())
        bag.add_topic(absolute(MARKERS), MARKERS_TYPE, qos=live_qos())
        bag.add_topic(DIAGNOSTICS, DIAGNOSTICS_TYPE, qos=[qos_profile(depth=10)])
        bag.add_topic(TF, TF_TYPE, qos=[qos_profile(depth=100)])
        bag.add_topic(TF_STATIC, TF_TYPE, qos=[qos_profile(transient_local=True, depth=1)])
        bag.write(TF_STATIC, stamp_ns(first.t),
                  types.serialize(frames.static(first.t), TF_TYPE))
        for start in range(0, n, BLOCK_SAMPLES):
            part = trajectory.rows(start, start + BLOCK_SAMPLES)
            columns = message_columns(part, donor, receiver, unwrap)
            bag.write_steps([absolute(topic) for topic, _ in columns], stamps_ns(part.t),
                            [encoders[topic].encode(len(part), c) for topic, c in columns])
            last = start + BLOCK_SAMPLES >= n
            while pending and (last or pending[0].t <= part.t[-1]):
                reading = pending.pop(0)
                for topic, msg in builder.sensor_messages(reading, suite):
                    bag.write(absolute(topic), stamp_ns(reading.t),
                              types.serialize(msg, sensors[topic]))
                    count += 1
            for i in np.flatnonzero(reported[start:start + BLOCK_SAMPLES]) + start:
                sample = trajectory.sample(i)
                bag.write(DIAGNOSTICS, stamp_ns(sample.t), types.serialize(
                    _status(builder, scenario, sample, events), DIAGNOSTICS_TYPE))
            rows = np.flatnonzero(marked[start:start + BLOCK_SAMPLES]) + start
            if len(rows):
                some = trajectory.take(rows)
                bag.write_steps([absolute(MARKERS), TF], stamps_ns(some.t), [
                    encoders[MARKERS].encode(len(some), picture.columns(some)),
                    encoders[TF].encode(len(some), frames.columns(some))])
            if progress is not None:
                progress(min(start + BLOCK_SAMPLES, n), n)
    return n * len(topics) + 2 * int(marked.sum()) + int(reported.sum()) + 1 + count


def _marker_samples(t, hz):
    """Mask of the samples that start a new 1/hz interval of sim time (none for hz <= 0)."""
    if hz <= 0.0:
        return np.zeros(len(t), dtype=bool)
    slot = np.floor(np.asarray(t) * hz + 1e-9)
    return np.concatenate([[True], slot[1:] != slot[:-1]])


def _status(builder, scenario, sample, events):
    """The /diagnostics status at one sample of an offline run: what sim_node would report
    then (the flow stops up to that time; a planned finish is OK: messages.flow_status)."""
    past = [(t, reason) for t, reason in events if t <= sample.t + 1e-9]
    values = {'sim_time_s': f'{sample.t:.6f}', 'transferred_kg': f'{sample.transferred:.6f}',
              'flow_rate_kg_s': sample.flow_rate}
    values.update({f'fuel_{n}_kg': f'{f:.6f}' for n, f in zip(sample.tank_names, sample.fuel)})
    values['flow_stop_reason'] = past[-1][1] if past else ''
    values.update({f'flow_stopped_{i}': f't = {t:.3f} s: {reason}'
                   for i, (t, reason) in enumerate(past, start=1)})
    level, message = flow_status(past[-1][1] if past and sample.flow_rate == 0.0 else None)
    return builder.diagnostics(sample.t, 'refuel_ros: refuel simulate', scenario.name,
                               level, message, values)
