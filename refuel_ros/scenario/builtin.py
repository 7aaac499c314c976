"""The built-in scenarios (config/scenarios) and reading a scenario file by name or path."""
import os
import stat
from pathlib import Path

from ..errors import ScenarioError
from ..resources import config_path
from .fields import FILE_MAX_BYTES, PATH_CHARS, show
from .loader import parse_scenario
from .model import DEFAULT_SCENARIO


def scenario_dir():
    """Directory of the built-in scenario files."""
    return config_path('scenarios')


def builtin_names():
    """Names of the built-in scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob('*.yaml'))


def load_scenario(name_or_path=DEFAULT_SCENARIO):
    """Load a built-in scenario by name, or a scenario file by path."""
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml') and not _is_file(path):
        path = scenario_dir() / f'{name_or_path}.yaml'
        if not _is_file(path):
            raise ScenarioError(f'no built-in scenario {show(str(name_or_path))}; choose one of '
                                f'{", ".join(builtin_names())} or give a path to a .yaml file')
    return parse_scenario(read_text_file(path), _short(str(path)))


def _is_file(path):
    try:
        return path.is_file()
    except OSError:  # e.g. a name longer than the file system allows
        return False


def _short(path):
    """A path for a message: whole if short, else its start and end."""
    if len(path) <= PATH_CHARS:
        return path
    return f'{path[:PATH_CHARS // 2 - 2]}...{path[-(PATH_CHARS // 2 - 1):]}'


def _read_at_most(fd, limit):
    chunks, size = [], 0
    while size < limit:
        chunk = os.read(fd, limit - size)
        if not chunk:
            break
        chunks.append(chunk)
        size += len(chunk)
    return b''.join(chunks)


def read_text_file(path, max_bytes=FILE_MAX_BYTES):
    """The UTF-8 text of a regular file of at most max_bytes; ScenarioError otherwise.

    Checked before reading: a FIFO would block for ever, /dev/zero never ends.
    """
    where = _short(str(path))
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise ScenarioError(f'{where}: cannot read: {exc.strerror}') from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ScenarioError(f'{where}: not a regular file')
        if info.st_size > max_bytes:
            raise ScenarioError(f'{where}: {info.st_size} bytes; a scenario is at most '
                                f'{max_bytes} bytes')
        data = _read_at_most(fd, max_bytes + 1)
    except OSError as exc:
        raise ScenarioError(f'{where}: cannot read: {exc.strerror}') from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:  # grew while we looked (or a /proc file that lies about size)
        raise ScenarioError(f'{where}: more than {max_bytes} bytes')
    try:
        return data.decode('utf-8')
    except UnicodeDecodeError as exc:
        raise ScenarioError(f'{where}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset '
                            f'{exc.start})') from None
