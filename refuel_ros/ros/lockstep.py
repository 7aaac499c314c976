"""Lockstep: after publishing step k, wait for a command stamped with step k's time.

Until the first answer ever arrives the node holds at step 0 and re-publishes it every
REPUBLISH_S, so a controller that joins late, after DDS discovery, still starts the run from
step 0. After that a command that does not come within ``timeout`` wall seconds is a timeout:
one warning per outage, the last command held, the step goes on."""
import time

from ..messages import stamp_ns

REPUBLISH_S = 1.0  # wall seconds between re-publications while no controller answers


class Lockstep:
    """The wait of a lockstep node (on: whether it runs in lockstep at all)."""

    def __init__(self, node, on, timeout):
        self.node = node
        self.on = on
        self.timeout = timeout
        self.reset()

    def reset(self):
        """A new run (or a refuel/reset): wait for an answer to the current step."""
        self.node.commands.awaiting = stamp_ns(self.node.sim.t) if self.on else None
        self.started = time.monotonic()
        self.last_republish = time.monotonic()
        self.timeouts = 0

    def stepped(self):
        """A step was published: wait for its answer."""
        if self.on:
            self.node.commands.awaiting = stamp_ns(self.node.sim.t)
            self.started = time.monotonic()

    def wait(self, now):
        """None when the step may go ahead, else seconds to wait (republishing if needed)."""
        node, commands = self.node, self.node.commands
        if commands.awaiting is None:
            return None
        if not commands.answered:
            if now - self.last_republish >= REPUBLISH_S:
                self.last_republish = now
                node.outputs.publish(node.sim.sample(), fresh=False)
            return REPUBLISH_S - (now - self.last_republish)
        remaining = self.timeout - (now - self.started)
        if remaining > 0.0:
            return remaining
        self.timeouts += 1
        if commands.controller != 'stale':  # one line per outage, not per step
            node.get_logger().warning(
                f'lockstep: no command for t = {node.sim.t:.6f} s within '
                f'{self.timeout:g} s; holding the last command and going on '
                '(controller: stale until it answers again; counted on /diagnostics)')
        commands.timed_out()
        return None
