"""Write a simulated Trajectory as a log with the topics, types and QoS of a live sim_node."""
from .. import __version__
from ..messages import CLOCK, MessageBuilder, output_topics, stamp_ns
from . import types
from .bag import BagWriter, qos_profile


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
    """
    tr = scenario.transfer
    builder = MessageBuilder(types.message_classes(), scenario.tank_index(tr.source),
                             scenario.tank_index(tr.target), tuple(trajectory.torques))
    topics = output_topics(trajectory.torques)
    count = 0
    with BagWriter(path, run_metadata(scenario, **info)) as bag:
        for topic, msgtype in topics.items():
            qos = [qos_profile(reliable=False, depth=1)] if topic == CLOCK else None
            bag.add_topic(absolute(topic), msgtype, qos=qos)
        for i in range(len(trajectory)):
            sample = trajectory.sample(i)
            ns = stamp_ns(sample.t)
            bag.write(CLOCK, ns, types.serialize(builder.clock(sample.t), topics[CLOCK]))
            for topic, msg in builder.messages(sample):
                bag.write(absolute(topic), ns, types.serialize(msg, topics[topic]))
            count += len(topics)
            if progress is not None:
                progress(i + 1, len(trajectory))
    return count
