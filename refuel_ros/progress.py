"""A one-line progress bar on stderr, drawn only on a terminal and after 1 s (a pipe or a log
file gets nothing); with ``counting`` it also shows done/total, the rate and the ETA."""
import sys
import time


class Progress:
    def __init__(self, label, stream=None, counting=None, clock=time.monotonic):
        self.label = label
        self.stream = stream or sys.stderr  # the one of now, not of import time
        self.counting = counting  # the unit counted ('runs'), or None for a percentage
        self.clock = clock
        self.start = clock()
        self.enabled = self.stream.isatty()
        self.drawn = False

    def __call__(self, done, total):
        if not self.enabled or self.clock() - self.start < 1.0:
            return
        self.stream.write('\r' + self.line(done, total))
        self.stream.flush()
        self.drawn = True

    def line(self, done, total):
        """The bar's text after done of total."""
        width = 30
        filled = int(width * done / max(total, 1))
        text = (f'{self.label} [{"#" * filled}{"." * (width - filled)}] '
                f'{100.0 * done / max(total, 1):5.1f} %')
        if self.counting:
            elapsed = max(self.clock() - self.start, 1e-9)
            rate = done / elapsed
            eta = f'{(total - done) / rate:.0f} s' if rate > 0.0 else '?'
            text += f' {done}/{total} {self.counting}, {rate:.3g}/s, ETA {eta}   '
        return text

    def close(self):
        if self.drawn:
            self.stream.write('\n')
