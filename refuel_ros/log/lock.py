"""One writer per log directory: the recorder (BagWriter) and `refuel log repair` hold an
advisory lock on the directory while they write in it, so a repair never swaps a file that
a recorder is still writing, and two repairs never remove each other's temporary file.

flock(2) on the directory itself: no lock file to leave behind, and the kernel drops the
lock when its holder dies (SIGKILL included), so a crash never leaves a log locked.
"""
import errno
import fcntl
import os


class Busy(Exception):
    """Another process holds the log directory's lock."""


def hold(directory):
    """Lock directory for this process; returns the descriptor to give release(). A file
    system without locks (some network mounts) is written unlocked, as before."""
    fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            os.close(fd)
            raise Busy(str(directory)) from None
        if exc.errno not in (errno.ENOLCK, errno.EINVAL, errno.EOPNOTSUPP):
            os.close(fd)
            raise
    return fd


def release(fd):
    """Drop the lock (closing the descriptor drops it)."""
    if fd is not None:
        os.close(fd)
