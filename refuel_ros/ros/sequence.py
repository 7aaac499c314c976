"""Counting lost messages from the publishers' own sequence numbers.

The middleware's message-lost events (what rosbag2's recorder counts) miss losses: a reliable
writer with a short history that drops samples a stalled reader never acknowledged sends that
reader a GAP, which Fast DDS does not report as lost. With `state_depth:=10` and a recorder
frozen now and then, 20 % of the missing messages were counted nowhere. Every DDS sample
carries its writer's sequence number (rmw's publication_sequence_number, per publisher gid),
so a jump from n to n + k means k - 1 samples of that publisher never reached this reader,
wherever they were dropped. What such a count cannot see: samples published after the last
one received (a recorder that stops first has not lost them, and sim_node waits for its
readers' acknowledgements at exit), and publishers whose rmw gives no sequence numbers, for
which the middleware's events are the count.
"""


class SequenceCheck:
    """Per topic: messages lost between received ones, and those a publisher had sent before
    this reader's first sample of it (not losses: before the recording)."""

    def __init__(self):
        self._last = {}  # (topic, publisher gid) -> last sequence number received
        self.lost = {}  # topic -> samples missing between received ones
        self.before_start = {}  # topic -> samples sent before the first received
        self.unsequenced = set()  # topics with a sample that carried no sequence number
        self.sequenced = set()  # topics with a sample that carried one

    def counts(self, topic):
        """True when the numbers count topic's losses: its samples all carried one."""
        return topic in self.sequenced and topic not in self.unsequenced

    def add_topic(self, topic):
        self.lost.setdefault(topic, 0)
        self.before_start.setdefault(topic, 0)

    def note(self, topic, info):
        """One received sample's message info (rclpy's dict); returns the samples of its
        publisher missing just before it."""
        number = info.get('publication_sequence_number')
        gid = info.get('publisher_gid')
        if not number or not isinstance(gid, dict) or number >= 1 << 63:  # rmw: unsupported
            self.unsequenced.add(topic)
            return 0
        self.sequenced.add(topic)
        self.add_topic(topic)
        key = (topic, bytes(gid.get('data', b'')))
        last = self._last.get(key)
        gap = 0
        if last is None:
            self.before_start[topic] += number - 1
        elif number > last + 1:
            gap = number - last - 1
            self.lost[topic] += gap
        if last is None or number > last:
            self._last[key] = number
        return gap
