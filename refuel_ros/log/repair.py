"""``refuel log repair LOG``: rebuild a log whose writer died before finishing (SIGKILL, power,
a full disk).

An unfinished MCAP file has no summary or footer, so indexed readers (rosbags, ros2 bag)
refuse it. Its complete chunks are still readable in order: a repair streams every record up
to the first damaged one into a new complete file with the same schemas, channels (encodings,
QoS, type hashes), messages (log and publish times, sequence numbers) and metadata records,
then writes metadata.yaml.

A repair never removes or overwrites a copy that holds data. The new file is written beside
the old one under a temporary name, pushed to the disk and read back whole; only then does it
take the log's file name, and the old file is kept as ``NAME.mcap.broken`` (``.broken.1``, ...
when that name is taken: a name is never reused). Until the swap, a failure (a full disk, a
crash, Ctrl-C) leaves every file as it was. A repair run again reads the old file and every
kept copy and rebuilds from the one that holds the most messages. A log whose .mcap is
complete is left alone; if only its metadata.yaml is missing or damaged, that is written again.
Every channel (two of one topic stay two), attachment and metadata record is copied.

The repair holds the log directory's lock (log/lock.py), as a recorder does while it writes:
a second repair, or a repair of a log still being recorded, changes nothing and says why.

Memory is bounded by one chunk (log/stream.py) whatever the log's length: the file is read
twice, once to count what is readable and once to copy it.
"""
import itertools
import os
import stat
from dataclasses import dataclass
from pathlib import Path

from mcap.records import Attachment, Channel, Message, Metadata, Schema

from ..errors import LogWriteError, RefuelError
from . import lock
from .bag import ROSBAG2_RECORD, RUN_METADATA, BagReader, BagWriter
from .metadata import load_yaml, write_metadata_yaml
from .stream import DamagedLog, OverLimit, records

BROKEN = '.broken'
_TEMP = '.repair-'  # .NAME.mcap.repair-PID.tmp
_YAML_MAX = 1 << 20  # characters of metadata YAML read
_WRITTEN_BY_WRITER = (ROSBAG2_RECORD, RUN_METADATA)  # BagWriter writes its own


@dataclass
class Repaired:
    """What a repair did: 'rebuilt', 'metadata' (metadata.yaml written again) or 'complete'
    (nothing to do); messages in the log now; the copy read; the old file's new name."""
    action: str
    messages: int
    source: Path
    kept_as: Path = None


@dataclass
class _Scan:
    """What a pass over one file found readable, and where reading stopped."""
    path: Path
    messages: int = 0
    channels: int = 0
    attachments: int = 0
    complete: bool = False
    stop: str = ''
    limited: bool = False  # stopped at this reader's bound, not at damage


def repair(log):
    """Repair the log directory log (see the module's text); returns a Repaired. A file
    that cannot be read or written (permissions, a read-only file system, a directory where
    a file was expected) is one RefuelError: every copy is still there, under its name."""
    log = Path(log)
    try:
        held = lock.hold(log) if log.is_dir() else None
    except lock.Busy:
        raise RefuelError(f'{log}: another process is writing this log (a recorder, or a '
                          'repair); nothing was changed') from None
    except OSError as exc:
        raise RefuelError(f'{log}: {exc.strerror or exc}; nothing was changed') from None
    try:
        return _repair(log)
    except OSError as exc:
        where = exc.filename or log
        raise RefuelError(f'{where}: {exc.strerror or exc}; the repair stopped and every copy '
                          'of the log is still there') from None
    finally:
        lock.release(held)


def _repair(log):
    target = _target(log)
    _remove_temporaries(log, target)
    found = {}  # path -> _Scan: the target is read once, not again among the copies
    if target.is_file() and not target.is_symlink():
        found[target] = _scan(target)
        if found[target].complete and _summary_readable(target):
            return _complete(log, target, found[target])
    copies = _copies(target)
    if not copies:
        raise RefuelError(f'{target}: no such file to repair')
    scans = [found.get(path) or _scan(path) for path in copies]
    best = max(scans, key=lambda s: (s.channels > 0, s.messages))  # first of equals: oldest
    limited = next((s for s in scans if s.limited), None)
    if limited is not None:  # it may hold more than can be read here: never replace it
        raise RefuelError(f'{limited.path}: cannot be read past {limited.messages} messages '
                          f'({limited.stop}); nothing was changed')
    if best.channels == 0:
        raise RefuelError(f'{best.path}: nothing readable to recover '
                          f'({best.stop or "no channels"}); nothing was changed')
    temp = log / f'.{target.name}{_TEMP}{os.getpid()}.tmp'
    try:
        writer = _rewrite(best.path, best.messages, log, target.name, temp)
        _verify(temp, best)
    except BaseException:  # a full disk, a bad file, Ctrl-C: the copies stay as they were
        temp.unlink(missing_ok=True)
        raise
    try:
        kept_as = _swap(temp, target)
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    _write_yaml(log, writer.bag_info(), _old_custom_data(log))
    return Repaired('rebuilt', best.messages, best.path, kept_as)


def describe(result, log):
    """One line for the user: what was done and where the old file is."""
    if result.action == 'complete':
        return f'{log}: complete ({result.messages} messages); nothing to repair'
    if result.action == 'metadata':
        return (f'{log}: the .mcap is complete ({result.messages} messages); '
                'metadata.yaml written again')
    kept = f'; the damaged file is kept as {result.kept_as.name}' if result.kept_as else ''
    source = '' if result.source.suffix == '.mcap' else f' from {result.source.name}'
    return f'{log}: rebuilt with {result.messages} messages{source}{kept}'


# ------------------------------------------------------------------------------ which file

def _target(log):
    """The .mcap file that the repaired log will hold."""
    if not log.is_dir():
        raise RefuelError(f'{log}: not a log directory (give the directory that holds '
                          'the .mcap file)')
    names = sorted(p.name for p in log.iterdir())  # not glob: a name may hold [ or *
    files = [n for n in names if n.endswith('.mcap') and not n.startswith('.')]
    for name in files:
        if (log / name).is_dir():
            raise RefuelError(f'{log / name}: a directory, not an MCAP file; nothing was '
                              'changed')
    if files:
        return log / files[0]
    kept = [n for n in names if f'.mcap{BROKEN}' in n and not n.startswith('.')]
    if kept:
        return log / kept[0][:kept[0].index(f'.mcap{BROKEN}') + len('.mcap')]
    raise RefuelError(f'{log}: no .mcap file to repair (give the log directory)')


def _copies(target):
    """The kept copies (oldest first), then the file itself: the candidates to rebuild from."""
    kept = [p for p in target.parent.iterdir() if p.name.startswith(target.name + BROKEN)
            and _kept_index(p, target) is not None]
    kept.sort(key=lambda p: _kept_index(p, target))
    return [p for p in kept + [target] if p.is_file() and not p.is_symlink()]


def _kept_index(path, target):
    suffix = path.name[len(target.name) + len(BROKEN):]
    if suffix == '':
        return 0
    n = suffix[1:]
    return int(n) if suffix[:1] == '.' and n.isascii() and n.isdigit() else None  # not '²'


def _remove_temporaries(log, target):
    """Files a killed repair left: never the only copy (the swap is the last step)."""
    stale = [p for p in log.iterdir() if p.name.startswith(f'.{target.name}{_TEMP}')
             and p.name.endswith('.tmp')]
    for path in [*stale, log / '.metadata.yaml.tmp']:
        if path.is_file() and not path.is_symlink():
            path.unlink(missing_ok=True)


# ------------------------------------------------------------------------------ reading

def _scan(path):
    """Count what is readable in path, without holding it."""
    found = _Scan(path)
    channels = set()
    with open(path, 'rb') as f:
        try:
            for record in records(f):
                if isinstance(record, Channel):
                    channels.add(record.id)
                elif isinstance(record, Message):
                    if record.channel_id not in channels:
                        raise DamagedLog(f'a message on channel {record.channel_id}, '
                                         'which was never defined')
                    found.messages += 1
                elif isinstance(record, Attachment):
                    found.attachments += 1
            found.complete = True
        except OverLimit as exc:
            found.stop, found.limited = str(exc), True
        except DamagedLog as exc:
            found.stop = str(exc)
    found.channels = len(channels)
    return found


def _good_records(path, messages):
    """The file's records up to its messages-th message and what follows it in the
    same readable stretch (channels, schemas, metadata)."""
    seen = 0
    with open(path, 'rb') as f:
        try:
            for record in records(f):
                if isinstance(record, Message):
                    if seen == messages:
                        return
                    seen += 1
                yield record
        except DamagedLog:
            return


# ------------------------------------------------------------------------------ writing

def _rewrite(source, messages, log, name, temp):
    """Copy source's first `messages` messages into temp, as a complete file."""
    run = next((dict(r.metadata) for r in _good_records(source, 0)
                if isinstance(r, Metadata) and r.name == RUN_METADATA), None)
    writer = BagWriter(log, run, file_name=name, data_path=temp)
    try:
        _copy(writer, _good_records(source, messages))
        writer.close(metadata_yaml=False)
    except BaseException:
        writer.abandon()
        raise
    return writer


def _copy(writer, stream):
    schemas, channels = {}, {}  # by id in the old file; channels: old id -> new id
    for record in stream:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel) and record.id not in channels:
            channels[record.id] = writer.copy_channel(record, schemas.get(record.schema_id))
        elif isinstance(record, Message):
            writer.write_channel(channels[record.channel_id], record.log_time, record.data,
                                 record.sequence, publish_ns=record.publish_time)
        elif isinstance(record, Attachment):
            writer.add_attachment(record)
        elif isinstance(record, Metadata) and record.name not in _WRITTEN_BY_WRITER:
            writer.add_metadata(record.name, dict(record.metadata))  # resets, ...


def _verify(temp, source):
    """Read the new file back whole before it replaces anything."""
    found = _scan(temp)
    if not found.complete or (found.messages, found.channels, found.attachments) != (
            source.messages, source.channels, source.attachments):
        raise LogWriteError(
            f'{temp}: the rebuilt file reads back with {found.messages} messages, '
            f'{found.channels} channels and {found.attachments} attachments, not '
            f'{source.messages}, {source.channels} and {source.attachments} '
            f'({found.stop or "incomplete" if not found.complete else "a copy that differs"}); '
            'nothing was changed')


def _swap(temp, target):
    """The new file takes target's name; the old one keeps its data under a new name.
    A hard link first, then an atomic rename: at no point is the old file gone."""
    kept_as = None
    if target.exists() and target.stat().st_size == 0:
        target.unlink()  # an empty file holds nothing to keep
    elif target.exists():
        for n in itertools.count():
            kept_as = target.with_name(target.name + BROKEN + (f'.{n}' if n else ''))
            try:
                os.link(target, kept_as)
                break
            except FileExistsError:
                continue
            except OSError:  # a file system without hard links
                if not kept_as.exists():
                    os.rename(target, kept_as)
                    break
    os.replace(temp, target)
    _sync_directory(target.parent)
    return kept_as


def _sync_directory(path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# ------------------------------------------------------------------------------ metadata.yaml

def _summary_readable(path):
    """True when the readers open path by its summary: every record readable is not enough
    (a writer that stopped before its summary left a file every tool refused, yet called
    complete here); such a file is rebuilt with one."""
    try:
        BagReader(path)
    except RefuelError:
        return False
    return True


def _complete(log, target, found):
    """A complete .mcap: only a missing or damaged metadata.yaml is written again, from the
    file's last rosbag2 record (what the writer wrote at close)."""
    if _yaml_ok(log, target, found.messages):
        return Repaired('complete', found.messages, target)
    info = None
    with open(target, 'rb') as f:
        for record in records(f):
            if isinstance(record, Metadata) and record.name == ROSBAG2_RECORD:
                info = record.metadata.get('serialized_metadata')
    if info is None:
        raise RefuelError(f'{target}: complete, but it holds no rosbag2 record to write '
                          'metadata.yaml from')
    info = load_yaml(info, _YAML_MAX)
    if not isinstance(info, dict) or 'version' not in info:  # aliases, over 1 MiB, not YAML
        raise RefuelError(f'{target}: complete, but its rosbag2 record is not metadata a log '
                          'may hold (malformed, aliased or over 1 MiB); metadata.yaml not '
                          'written')
    _write_yaml(log, info, {})
    return Repaired('metadata', found.messages, target)


def _old_yaml(log):
    """rosbag2_bagfile_information of the metadata.yaml there, or None (also when it is no
    regular file: a FIFO would block the repair for ever)."""
    try:
        fd = os.open(log / 'metadata.yaml', os.O_RDONLY | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        with os.fdopen(fd, encoding='utf-8', errors='replace', closefd=False) as f:
            value = load_yaml(f.read(_YAML_MAX + 1), _YAML_MAX)
    except OSError:
        return None
    finally:
        os.close(fd)
    info = value.get('rosbag2_bagfile_information') if isinstance(value, dict) else None
    return info if isinstance(info, dict) else None


def _yaml_ok(log, target, messages):
    """metadata.yaml is there, names this file and counts its messages (a yaml left from
    before a repair whose last step failed does not)."""
    info = _old_yaml(log)
    return info is not None and info.get('message_count') == messages and \
        target.name in (info.get('relative_file_paths') or ())


def _old_custom_data(log):
    """custom_data of a metadata.yaml that is there and readable (a recorder's loss counts)."""
    data = (_old_yaml(log) or {}).get('custom_data')
    return {str(k): str(v) for k, v in data.items()} if isinstance(data, dict) else {}


def _write_yaml(log, info, old_custom):
    custom = dict(old_custom)
    new = info.get('custom_data')
    if isinstance(new, dict):  # a foreign record may hold anything there
        custom.update((str(k), str(v)) for k, v in new.items())
    info = dict(info, custom_data=custom)
    try:
        write_metadata_yaml(log, info)
    except LogWriteError as exc:
        raise LogWriteError(f'{exc}; the .mcap is complete: run the repair again when there '
                            'is room') from None
