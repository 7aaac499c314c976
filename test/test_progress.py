"""Progress: redrawn in place on a terminal; one plain line every PIPE_PERIOD_S elsewhere
(issue 22: a long run into a pipe or a log file said nothing for hours). Time is a fake
clock, so what is asserted is what the code wrote at each moment it was told."""
import io

from refuel_ros.progress import PIPE_PERIOD_S, Progress


class _Stream(io.StringIO):
    def __init__(self, tty):
        super().__init__()
        self.tty = tty

    def isatty(self):
        return self.tty


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def _run(tty, seconds, counting=None):
    stream, clock = _Stream(tty), _Clock()
    progress = Progress('simulating', stream=stream, clock=clock, counting=counting)
    for k in range(seconds + 1):  # told once a second, as a long solve tells it
        clock.now = 100.0 + k
        progress(k, seconds)
    progress.close()
    return stream.getvalue()


def test_a_pipe_gets_one_plain_line_every_few_seconds():
    out = _run(tty=False, seconds=21)
    lines = out.splitlines()
    assert len(lines) == 21 // int(PIPE_PERIOD_S) and '\r' not in out and '#' not in out
    assert lines[0] == f'simulating: {100 * PIPE_PERIOD_S / 21:.1f} %, {PIPE_PERIOD_S:.0f} s'


def test_a_short_run_into_a_pipe_says_nothing():
    assert _run(tty=False, seconds=int(PIPE_PERIOD_S) - 1) == ''


def test_counted_progress_in_a_pipe_has_the_rate_and_eta():
    line = _run(tty=False, seconds=10, counting='runs').splitlines()[0]
    assert line == 'simulating: 50.0 % 5/10 runs, 1/s, ETA 5 s, 5 s'


def test_a_terminal_gets_the_bar_redrawn_in_place_and_one_newline():
    out = _run(tty=True, seconds=3)
    assert out.count('\r') == 3 and out.endswith('\n') and out.count('\n') == 1
    assert '[##############################] 100.0 %' in out.rsplit('\r', 1)[1]
