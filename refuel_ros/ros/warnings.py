"""How sim_node tells people about trouble: one throttle per kind of warning, and diagnostics
warnings that clear once their cause has stopped."""
import time

from ..errors import fold

NOTE_CHARS = 300  # a note names what a user sent: a 1 MB frame_id is cut to this
THROTTLE_S = 2.0  # wall seconds between two log lines of one kind
HOLD_REPORTS = 3  # /diagnostics reports (1 Hz) a counted event keeps its WARN after the last


class Throttle:
    """Log a (kind, text) note unless one of that kind was logged in the last THROTTLE_S.

    rclpy's throttle_duration_sec is keyed by the calling line, so one _warn() helper would
    let a flood of saturation notes hide every wrong-frame note; this keys by kind."""

    def __init__(self, logger, period=THROTTLE_S):
        self.logger = logger
        self.period = period
        self.last = {}  # kind -> monotonic time of its last line
        self.suppressed = {}  # kind -> notes not logged since that line

    def __call__(self, note):
        if not note:
            return
        kind, text = note
        now = time.monotonic()
        if now - self.last.get(kind, -self.period) < self.period:
            self.suppressed[kind] = self.suppressed.get(kind, 0) + 1
            return
        skipped = self.suppressed.pop(kind, 0)
        self.last[kind] = now
        self.logger.warning(fold(text, NOTE_CHARS)
                            + (f' ({skipped} more like it since the last line)'
                               if skipped else ''))


class Recent:
    """Which counters moved within the last HOLD_REPORTS reports: a WARN that is about now.
    Counted in reports, not seconds, so what a report says depends only on the counts."""

    def __init__(self, hold=HOLD_REPORTS):
        self.hold = hold
        self.values = {}  # name -> value at the last report
        self.age = {}  # name -> reports since it last moved

    def update(self, counters):
        """Take one report's counter values; return the names that moved recently."""
        for name, value in counters.items():
            moved = value != self.values.get(name, 0)
            self.age[name] = 0 if moved else self.age.get(name, self.hold) + 1
            self.values[name] = value
        return {name for name, age in self.age.items() if age < self.hold}
