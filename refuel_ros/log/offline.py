"""Write a simulated Trajectory as a log with the topics, types and QoS of a live sim_node."""
import numpy as np

from .. import __version__
from ..errors import RefuelError
from ..messages import (
    CLOCK, DIAGNOSTICS, DIAGNOSTICS_TYPE, OK, WARN, MessageBuilder, message_columns,
    output_topics, sensor_topics, stamp_ns, stamps_ns)
from ..sensors.suite import SensorSuite
from ..markers import MARKERS, MARKERS_TYPE, MarkerBuilder
from . import types
from .bag import BagWriter, qos_profile
from .batch import BatchEncoder

BLOCK_SAMPLES = 2000  # samples encoded at once: large enough to amortise, small for memory
STATE_DEPTH = 1000  # sim_node's default state_depth: the QoS a live run offers
MARKERS_HZ = 10.0  # sim_node's default markers_hz (offline: per second of sim time)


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
    events, the simulator's (t, reason) flow stops, go into the closing /diagnostics status.
    refuel/markers are written for the samples that start a new 1/markers_hz interval of sim
    time (every sample at the default 1 Hz output).
    Messages are encoded a block of samples at a time (log/batch.py), as bytes equal to
    MessageBuilder's messages serialized one by one.
    """
    tr = scenario.transfer
    donor, receiver = scenario.tank_index(tr.source), scenario.tank_index(tr.target)
    builder = MessageBuilder(types.message_classes(), donor, receiver,
                             tuple(trajectory.torques), trajectory.slosh_labels,
                             trajectory.wheel_names)
    topics = output_topics(trajectory.torques, bool(trajectory.slosh_labels),
                           bool(trajectory.wheel_names))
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
    marked = _marker_samples(trajectory.t, markers_hz)
    count = 0
    with BagWriter(path, run_metadata(scenario, **info)) as bag:
        for topic, msgtype in list(topics.items()) + list(sensors.items()):
            bag.add_topic(absolute(topic), msgtype, qos=live_qos())
        bag.add_topic(absolute(MARKERS), MARKERS_TYPE, qos=live_qos())
        bag.add_topic(DIAGNOSTICS, DIAGNOSTICS_TYPE, qos=[qos_profile(depth=10)])
        for start in range(0, n, BLOCK_SAMPLES):
            part = trajectory.rows(start, start + BLOCK_SAMPLES)
            columns = message_columns(part, donor, receiver)
            bag.write_steps([absolute(topic) for topic, _ in columns], stamps_ns(part.t),
                            [encoders[topic].encode(len(part), c) for topic, c in columns])
            last = start + BLOCK_SAMPLES >= n
            while pending and (last or pending[0].t <= part.t[-1]):
                reading = pending.pop(0)
                for topic, msg in builder.sensor_messages(reading, suite):
                    bag.write(absolute(topic), stamp_ns(reading.t),
                              types.serialize(msg, sensors[topic]))
                    count += 1
            rows = np.flatnonzero(marked[start:start + BLOCK_SAMPLES]) + start
            if len(rows):
                some = trajectory.take(rows)
                bag.write_steps([absolute(MARKERS)], stamps_ns(some.t), [
                    encoders[MARKERS].encode(len(some), picture.columns(some))])
            if progress is not None:
                progress(min(start + BLOCK_SAMPLES, n), n)
        last = trajectory.sample(n - 1)
        bag.write(DIAGNOSTICS, stamp_ns(last.t), types.serialize(
            _summary(builder, scenario, last, events), DIAGNOSTICS_TYPE))
    return n * len(topics) + int(marked.sum()) + 1 + count


def _marker_samples(t, hz):
    """Mask of the samples that start a new 1/hz interval of sim time (none for hz <= 0)."""
    if hz <= 0.0:
        return np.zeros(len(t), dtype=bool)
    slot = np.floor(np.asarray(t) * hz + 1e-9)
    return np.concatenate([[True], slot[1:] != slot[:-1]])


def _summary(builder, scenario, last, events):
    """The closing /diagnostics status of an offline run: what sim_node would report."""
    values = {'sim_time_s': f'{last.t:.6f}', 'transferred_kg': f'{last.transferred:.6f}',
              'flow_rate_kg_s': last.flow_rate}
    values.update({f'fuel_{n}_kg': f'{f:.6f}' for n, f in zip(last.tank_names, last.fuel)})
    values['flow_stop_reason'] = events[-1][1] if events else ''
    values.update({f'flow_stopped_{i}': f't = {t:.3f} s: {reason}'
                   for i, (t, reason) in enumerate(events, start=1)})
    message = f'finished; flow stopped: {events[-1][1]}' if events else 'finished'
    return builder.diagnostics(last.t, 'refuel_ros: refuel simulate', scenario.name,
                               WARN if events else OK, message, values)
