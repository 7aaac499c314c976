"""The one exception type users see: its message names the file/key/topic and the fix; and
the two ways a message is kept to one short line."""


def clip(text, chars):
    """text of at most chars characters, '…' marking a cut."""
    return text if len(text) <= chars else text[:chars - 1] + '…'


def fold(text, chars):
    """text on one line (every run of white space, newlines too, becomes one space), clipped."""
    return clip(' '.join(str(text).split()), chars)


class RefuelError(Exception):
    """A problem with a scenario, a log, a command-line argument or an input value."""

    def one_line(self):
        """The message as one line (a path or a value may hold a newline)."""
        return str(self).replace('\r', '\\r').replace('\n', '\\n')


class ScenarioError(RefuelError):
    """A scenario file or dictionary that cannot be simulated as written."""


class InputError(RefuelError):
    """A rejected simulator input (non-finite torque, unknown tank, ...)."""


class LogWriteError(RefuelError):
    """A log could not be written (disk full, file size limit, I/O error): it stops there."""


class SimulationError(RefuelError):
    """The state left floating point (NaN or inf): the run stops there, nothing is written."""
