"""Write a simulated Trajectory as a log with the topics, types and QoS of a live sim_node."""
from .. import __version__
from ..errors import RefuelError
from ..messages import CLOCK, MessageBuilder, message_columns, output_topics, stamps_ns
from . import types
from .bag import BagWriter, qos_profile
from .batch import BatchEncoder

BLOCK_SAMPLES = 2000  # samples encoded at once: large enough to amortise, small for memory


def absolute(topic):
    """Topic name as recorded from a node in the root namespace."""
    return topic if topic.startswith('/') else '/' + topic


def run_metadata(scenario, **info):
    """The `refuel_ros` metadata record: scenario YAML plus run settings as strings."""
    meta = {'scenario': scenario.text, 'scenario_name': scenario.name,
            'refuel_ros_version': __version__}
    meta.update({k: str(v) for k, v in info.items()})
    return meta


def write_trajectory(path, trajectory, scenario, progress=None, **info):
    """Write every sample of trajectory to a new log directory path; returns message count.

    progress(i, n), if given, is called as samples are written. info goes to the run metadata.
    Messages are encoded a block of samples at a time (log/batch.py), as bytes equal to
    MessageBuilder's messages serialized one by one.
    """
    tr = scenario.transfer
    donor, receiver = scenario.tank_index(tr.source), scenario.tank_index(tr.target)
    builder = MessageBuilder(types.message_classes(), donor, receiver,
                             tuple(trajectory.torques))
    topics = output_topics(trajectory.torques)
    n = len(trajectory)
    if n == 0:
        raise RefuelError('nothing to write: the trajectory has no samples')
    first = trajectory.sample(0)
    templates = dict(builder.messages(first), **{CLOCK: builder.clock(first.t)})
    encoders = {topic: BatchEncoder(topics[topic], templates[topic]) for topic in topics}
    with BagWriter(path, run_metadata(scenario, **info)) as bag:
        for topic, msgtype in topics.items():
            qos = [qos_profile(reliable=False, depth=1)] if topic == CLOCK else None
            bag.add_topic(absolute(topic), msgtype, qos=qos)
        for start in range(0, n, BLOCK_SAMPLES):
            part = trajectory.rows(start, start + BLOCK_SAMPLES)
            columns = message_columns(part, donor, receiver)
            bag.write_steps([absolute(topic) for topic, _ in columns], stamps_ns(part.t),
                            [encoders[topic].encode(len(part), c) for topic, c in columns])
            if progress is not None:
                progress(min(start + BLOCK_SAMPLES, n), n)
    return n * len(topics)
