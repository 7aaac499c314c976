"""SIGINT/SIGTERM as a flag; imports nothing heavy, so entry points install it first."""
import signal
import sys


class Signals:
    """SIGINT/SIGTERM as a flag the main loop polls, instead of rclpy's handlers.

    rclpy's handlers shut the context down from a thread of their own, concurrently with
    whatever the main thread is doing in rcl (a publish, a serialisation): that race crashed
    the node with SIGSEGV (about 1 in 27 Ctrl-C's), and a second signal raised
    KeyboardInterrupt in the middle of finalising a log. Here a signal only sets a flag; the
    loop returns, and the main thread finalises, destroys and shuts down alone. A signal
    during finalising is counted, not raised: the log is always finished.
    """

    def __init__(self):
        self.count = 0
        self.finalising = False

    def install(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)
        return self

    def _on_signal(self, signum, frame):
        self.count += 1
        if self.finalising:
            print(f'{signal.Signals(signum).name} while finalising: finishing the log first',
                  file=sys.stderr, flush=True)

    def __call__(self):
        """True once a stop was asked for."""
        return self.count > 0
