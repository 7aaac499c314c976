"""Progress on stderr: on a terminal a one-line bar redrawn in place after 1 s; elsewhere (a
pipe, a batch job's log file) one plain line every PIPE_PERIOD_S, so a long run is seen to
move. With ``counting`` it also shows done/total, the rate and the ETA."""
import sys
import time

TERMINAL_AFTER_S = 1.0  # a run shorter than this draws nothing
PIPE_PERIOD_S = 5.0  # s between two lines when stderr is not a terminal


class Progress:
    def __init__(self, label, stream=None, counting=None, clock=time.monotonic):
        self.label = label
        self.stream = stream or sys.stderr  # the one of now, not of import time
        self.counting = counting  # the unit counted ('runs'), or None for a percentage
        self.clock = clock
        self.start = clock()
        self.terminal = self.stream.isatty()
        self.next_line = self.start + PIPE_PERIOD_S
        self.drawn = False

    def __call__(self, done, total):
        now = self.clock()
        if self.terminal:
            if now - self.start >= TERMINAL_AFTER_S:
                self._write('\r' + self.line(done, total))
                self.drawn = True
        elif now >= self.next_line:
            self.next_line = now + PIPE_PERIOD_S
            self._write(self.plain(done, total) + '\n')

    def _write(self, text):
        self.stream.write(text)
        self.stream.flush()

    def line(self, done, total):
        """The bar's text after done of total."""
        width = 30
        filled = int(width * done / max(total, 1))
        text = (f'{self.label} [{"#" * filled}{"." * (width - filled)}] '
                f'{100.0 * done / max(total, 1):5.1f} %')
        return text + (self._counts(done, total) + '   ' if self.counting else '')

    def plain(self, done, total):
        """One log line: what a batch user greps."""
        return (f'{self.label}: {100.0 * done / max(total, 1):.1f} %'
                + (self._counts(done, total) if self.counting else '')
                + f', {self.clock() - self.start:.0f} s')

    def _counts(self, done, total):
        rate = done / max(self.clock() - self.start, 1e-9)
        eta = f'{(total - done) / rate:.0f} s' if rate > 0.0 else '?'
        return f' {done}/{total} {self.counting}, {rate:.3g}/s, ETA {eta}'

    def close(self):
        if self.drawn:
            self.stream.write('\n')
