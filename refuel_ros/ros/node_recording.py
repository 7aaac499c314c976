"""A node's own recording as the node uses it: written while it lasts, ended (not the run)
by a write error, finalised at exit with an error line and exit 1 when that fails."""
from ..errors import LogWriteError
from .lifetime import say
from .recording import NodeRecording


class RecordingSlot:
    """The node's recording, or None once it stopped (error: why)."""

    def __init__(self, node, path, scenario, **info):
        self.node = node
        self.recording = NodeRecording(path, scenario, **info) if path else None
        self.error = None

    @property
    def active(self):
        return self.recording is not None

    def add_topic(self, name, msgtype, qos, fixed=False):
        self.recording.add_topic(name, msgtype, qos, fixed)

    def write(self, name, t_ns, msg):
        """The CDR bytes written (None when not recording): a write error (disk full) ends
        the recording, not the run."""
        if self.recording is None:
            return None
        try:
            return self.recording.write(name, t_ns, msg)
        except LogWriteError as exc:
            self._failed(exc)
            return None

    def note_reset(self, t_ns):
        self._guarded(lambda r: r.note_reset(t_ns))

    def flush(self):
        """At most 1 s of the recording is lost to a SIGKILL (the node flushes every second)."""
        self._guarded(lambda r: r.flush())

    def _guarded(self, action):
        if self.recording is not None:
            try:
                action(self.recording)
            except LogWriteError as exc:
                self._failed(exc)

    def _failed(self, exc):
        self.error = str(exc)
        self.recording = None
        self.node.exit_code = 1  # the run goes on, but a script must learn the log is short
        self.node.get_logger().error(f'recording stopped, simulation goes on: {exc}')

    def close(self):
        """Finalise (safe to call twice, also after rclpy shut down); a full disk at the last
        moment is an error line and exit 1, as mid-run."""
        if self.recording is None:
            return
        recording, self.recording = self.recording, None
        say(self.node, f'finalising the recording ({recording.count} messages)')
        try:
            recording.close()
            say(self.node, f'recording finalised ({recording.count} messages)')
        except LogWriteError as exc:
            say(self.node, f'recording could not be finalised: {exc}', level='error')
            self.node.exit_code = 1
