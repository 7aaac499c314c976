"""Reading a child process's output line by line with a deadline, for process tests.

select() tells whether the pipe has bytes; a buffered readline() may have pulled more lines
than it returned, which select() then no longer reports. So bytes are read with os.read and
split here, and lines already read are searched first."""
import os
import select
import time


class LineReader:
    def __init__(self, proc):
        self.proc = proc
        self.lines = []  # every complete line read so far
        self._next = 0  # first line not yet searched
        self._partial = ''

    def wait_for(self, text, timeout=60.0):
        """Read until a line contains text; return the lines from the previous match (or the
        start) up to it. On timeout the process is killed and the output is in the error."""
        deadline = time.monotonic() + timeout
        start = self._next
        while True:
            while self._next < len(self.lines):
                self._next += 1
                if text in self.lines[self._next - 1]:
                    return ''.join(self.lines[start:self._next])
            left = deadline - time.monotonic()
            if left <= 0 or not self._read(min(left, 0.1)):
                if left <= 0 or self.proc.poll() is not None:
                    self.proc.kill()
                    raise AssertionError(f'{text!r} not printed within {timeout} s:\n'
                                         + ''.join(self.lines) + self._partial)

    def _read(self, wait):
        """Read what the pipe has within wait s; False at end of output."""
        fd = self.proc.stdout.fileno()
        if not select.select([fd], [], [], wait)[0]:
            return True
        chunk = os.read(fd, 65536)
        if not chunk:
            return False
        text = self._partial + chunk.decode(errors='replace')
        *complete, self._partial = text.split('\n')
        self.lines += [line + '\n' for line in complete]
        return True

    def rest(self):
        """Everything after the last complete line, once the process has ended."""
        out = self.proc.stdout.read()
        return self._partial + (out or '')
