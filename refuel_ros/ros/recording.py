"""sim_node's in-process recording (`record` parameter): its outputs and the inputs it received,
written with the log writer straight from the node, so nothing a DDS hop drops is missing.

Fast CDR leaves alignment padding uninitialised (it held heap bytes: two identical runs gave
different logs, and a few bytes of process memory went out). What is recorded, and published
in its place, has the padding zeroed: for a topic whose layout is fixed for the run (the
state topics, markers) by the padding ranges found once from its first message; for others
(/diagnostics, the inputs) by a rosbags decode and encode.
"""
from rclpy.serialization import serialize_message

from ..log import types
from ..log.bag import RESET_RECORD, BagWriter
from ..log.batch import padding
from ..log.offline import run_metadata


def offered_qos(profile):
    """An rclpy QoSProfile as one rosbag2 v9 offered_qos_profiles entry, as it is: policy
    names as rmw's *_to_str spells them (keep_last, best_effort, transient_local, unknown,
    ...), durations in sec/nsec (rosbag2_storage qos.cpp encode)."""
    def duration(d):
        sec, nsec = divmod(d.nanoseconds, 1_000_000_000)
        return {'sec': sec, 'nsec': nsec}
    return {'history': profile.history.name.lower(), 'depth': profile.depth,
            'reliability': profile.reliability.name.lower(),
            'durability': profile.durability.name.lower(),
            'deadline': duration(profile.deadline), 'lifespan': duration(profile.lifespan),
            'liveliness': profile.liveliness.name.lower(),
            'liveliness_lease_duration': duration(profile.liveliness_lease_duration),
            'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions)}


class NodeRecording:
    """A log being written by a running node; log time is the sim time of each message."""

    def __init__(self, path, scenario, **info):
        self.bag = BagWriter(path, run_metadata(scenario, generator='sim_node', **info))
        self.count = 0
        self.resets = 0
        self.layouts = {}

    def add_topic(self, name, msgtype, qos, fixed=False):
        """Register a topic with the rclpy QoSProfile its publisher offers (or, for an input,
        the subscription's); fixed: its messages keep one layout all run."""
        self.bag.add_topic(name, msgtype, qos=[offered_qos(qos)])
        self.layouts[name] = [msgtype, fixed, None]  # type, fixed, (size, padding ranges)

    def write(self, name, t_ns, message):
        """Serialize and write message; returns its CDR bytes (for the node to publish: Fast
        CDR leaves padding bytes uninitialised, so only these very bytes on the wire make a
        recorder's log equal to this one byte for byte). They are zero-padded to a multiple
        of 4 bytes, as a DDS reader receives every sample; CDR readers ignore the tail."""
        data = self._zero_padding(name, serialize_message(message))
        data += bytes(-len(data) % 4)  # Fast DDS pads every sample to 4 bytes on the wire
        self.bag.write(name, t_ns, data)
        self.count += 1
        return data

    def _zero_padding(self, name, data):
        layout = self.layouts[name]
        msgtype, fixed, known = layout
        if fixed and known is not None and known[0] == len(data):
            out = bytearray(data)
            for start, end in known[1]:
                out[start:end] = bytes(end - start)
            return bytes(out)
        message = types.deserialize(data, msgtype)
        clean = types.serialize(message, msgtype)
        if fixed and known is None:
            layout[2] = (len(clean), padding(msgtype, message))
        return clean

    def flush(self):
        """Close the open chunk: a SIGKILL after this loses nothing written before it."""
        self.bag.flush()

    def note_reset(self, t_ns):
        """Mark a refuel/reset call (at sim time t_ns before it): refuel resim needs to know
        that the log's time base starts again."""
        self.resets += 1
        self.bag.add_metadata(f'{RESET_RECORD}{self.resets}', {'before_t_ns': t_ns})

    def close(self):
        self.bag.close()
