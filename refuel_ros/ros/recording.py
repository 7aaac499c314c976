"""sim_node's in-process recording (`record` parameter): its outputs and the inputs it received,
written with the log writer straight from the node, so nothing a DDS hop drops is missing."""
from rclpy.serialization import serialize_message

from ..log.bag import RESET_RECORD, BagWriter, qos_profile
from ..log.offline import run_metadata


class NodeRecording:
    """A log being written by a running node; log time is the sim time of each message."""

    def __init__(self, path, scenario, **info):
        self.bag = BagWriter(path, run_metadata(scenario, generator='sim_node', **info))
        self.count = 0
        self.resets = 0

    def add_topic(self, name, msgtype, reliable=True, depth=10):
        self.bag.add_topic(name, msgtype, qos=[qos_profile(reliable=reliable, depth=depth)])

    def write(self, name, t_ns, message):
        self.bag.write(name, t_ns, serialize_message(message))
        self.count += 1

    def note_reset(self, t_ns):
        """Mark a refuel/reset call (at sim time t_ns before it): refuel resim needs to know
        that the log's time base starts again."""
        self.resets += 1
        self.bag.add_metadata(f'{RESET_RECORD}{self.resets}', {'before_t_ns': t_ns})

    def close(self):
        self.bag.close()
