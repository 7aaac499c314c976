"""The twin check: two sim_nodes of one fully qualified name on one domain."""
import os
import random
import time

from diagnostic_msgs.msg import DiagnosticArray

from ..errors import RefuelError


class NameCheck:
    """Two nodes of one name interleave their outputs and both obey one reset or
    SetParameters call; the newer one must go. DDS discovery of a running peer took 0.3 to
    2.7 s here, so for the first ``seconds`` after start the graph is polled. Age comes from
    /diagnostics, where every sim_node says when it started (``started_at_ns``, with an
    ``instance`` id to tell twins apart): seeing an older twin stops this node (RefuelError,
    exit 2); a twin whose age is not heard within UNKNOWN_S is taken as older. A twin that
    appears after the window is the other node's to refuse; until it does, /diagnostics
    reports ERROR."""

    PERIOD_S = 0.1  # a graph query costs tens of µs: negligible at this rate
    UNKNOWN_S = 10.0  # wall s a twin may stay without saying its age

    def __init__(self, node, seconds):
        self.node = node
        self.started = (time.time_ns(), f'{os.getpid()}-{random.getrandbits(32):08x}')
        self.until = time.monotonic() + seconds
        self.next = 0.0
        self.warned = False
        self.seen_at = None  # when a twin of unknown age was first seen
        self.ages = {}  # instance -> started_at_ns of same-named nodes heard on /diagnostics
        self.sub = None
        if seconds > 0.0:
            self.sub = node.create_subscription(DiagnosticArray, '/diagnostics',
                                                node.guard(self._on_diagnostics), 10)

    @property
    def instance(self):
        return self.started[1]

    def _on_diagnostics(self, msg):
        for status in msg.status:
            if status.name != self.node.status_name:
                continue
            values = {kv.key: kv.value for kv in status.values}
            if values.get('instance', self.instance) != self.instance:
                self.ages[values['instance']] = int(values.get('started_at_ns', '0'))

    def twins(self):
        """Nodes on the graph with this node's fully qualified name, itself included."""
        me = self.node.get_fully_qualified_name()
        return sum(1 for n in self.node.get_fully_qualified_node_names() if n == me)

    def poll(self, now):
        if now < self.next or (now >= self.until and self.seen_at is None):
            if now >= self.until and self.sub is not None:
                self.node.destroy_subscription(self.sub)
                self.sub = None
            return
        self.next = now + self.PERIOD_S
        if self.twins() < 2:
            self.seen_at = None
            return
        older = [i for i, t in self.ages.items() if (t, i) < self.started]
        self.seen_at = self.seen_at or now
        unheard = not self.ages and now - self.seen_at > self.UNKNOWN_S
        if older or unheard:  # a younger twin, heard, is its own to refuse
            raise RefuelError(
                f'another node named {self.node.get_fully_qualified_name()} is already running'
                ' on this ROS domain; give this one its own namespace (--ros-args -r '
                '__ns:=/stack2) or name (-r __node:=sim2)')
