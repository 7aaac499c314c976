"""rosbag2 directories with one MCAP file: ``NAME/metadata.yaml`` (v9) + ``NAME/NAME_0.mcap``.

The MCAP file has profile ``ros2``, ``ros2msg`` schemas (the installed .msg files, as rosbag2
writes them: log/schemas.py), ``cdr`` messages, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, zstd chunks, ``rosbag2`` metadata records and a ``refuel_ros`` metadata
record holding the scenario YAML, so a log re-simulates alone.

The ``rosbag2`` record is what rosbag2_storage_mcap writes (mcap_storage.cpp update_metadata):
key ``serialized_metadata``, the BagMetadata YAML at its root (``version: 9`` ...), once at
open as a placeholder and once at close; its reader takes the last. Only metadata.yaml wraps
the same fields in ``rosbag2_bagfile_information``.
Timestamps: log_time = publish_time = the message's sim time in ns (DESIGN.md §4).
"""
import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import yaml
from mcap.reader import make_reader
from mcap.records import Message, Metadata

from ..errors import LogWriteError, RefuelError
from . import lock, stream, types
from .mcap_writer import McapWriter, message_rows
from .metadata import parse_qos, qos_profile, qos_yaml, write_metadata_yaml

_NEVER_NS = 9223372036854775807  # rosbag2's placeholder starting time (INT64_MAX)
ROSBAG2_RECORD = 'rosbag2'
RUN_METADATA = 'refuel_ros'
RESET_RECORD = 'refuel_ros_reset_'  # + a count: one metadata record per refuel/reset call


CHUNK_MAX = 256 << 20  # bytes a chunk may declare uncompressed (ours are 1 MiB)
DECODE_MAX = 1 << 20  # bytes of one message decoded (ours are < 64 KiB: the markers)


def _foreign(channel, schema):
    """Why a channel's messages cannot be decoded here, or '' when they can."""
    if channel.message_encoding != 'cdr':
        return f'message encoding {channel.message_encoding[:40]!r}, not cdr'
    if schema is None:
        return 'no schema'
    if schema.encoding != 'ros2msg':
        return f'schema encoding {schema.encoding[:40]!r}, not ros2msg'
    if not types.known(schema.name):
        return f'type {schema.name[:80]!r} is not one this package reads'
    return ''


def _indexed(f, offset):
    """Entries of the message index record at offset (opcode, length, channel id, then the
    entries' byte count; 16 bytes an entry)."""
    f.seek(offset + 1 + 8 + 2)
    return int.from_bytes(f.read(4), 'little') // 16


def _span(summary):
    """(first, last) log time in ns: the statistics record's, else the chunk indexes'."""
    stats = summary.statistics
    if stats is not None and stats.message_count:
        return stats.message_start_time, stats.message_end_time
    indexes = summary.chunk_indexes
    if not indexes:
        return 0, 0
    return (min(i.message_start_time for i in indexes),
            max(i.message_end_time for i in indexes))


class BagWriter:
    """Write a rosbag2 MCAP directory. Use as a context manager, or call close()."""

    def __init__(self, path, run_metadata=None, chunk_size=1 << 20, file_name=None,
                 data_path=None):
        """file_name: the .mcap file's name in an existing directory path (by default path is
        created, and the file is NAME_0.mcap); data_path: where its bytes go meanwhile, when
        not there (log repair writes beside the file it replaces)."""
        self.path = Path(path)
        self.file_name = file_name or f'{self.path.name}_0.mcap'
        self.data_path = Path(data_path) if data_path else self.path / self.file_name
        self._staged = data_path is not None
        self.failed = None  # the error that stopped writing, if one did
        self._lock = None  # a repair (staged) holds the directory's lock itself
        try:
            if file_name is None:
                if self.path.exists() or self.path.is_symlink():
                    raise RefuelError(f'{self.path}: already exists; choose a new log '
                                      'directory')
                self.path.mkdir(parents=True)
                self._lock = lock.hold(self.path)
            self._file = open(self.data_path, 'xb' if data_path else 'wb')
        except lock.Busy:
            raise RefuelError(f'{self.path}: another process is writing this log') from None
        except OSError as exc:
            self._unlock()
            raise RefuelError(f'{self.path}: cannot create a log here: '
                              f'{exc.strerror or exc}') from None
        self._mcap = McapWriter(self._file, chunk_size=chunk_size)
        self._channels = {}  # channel id -> dict(name, channel, type, qos, hash, count)
        self._topics = {}  # name -> its first channel's dict
        self._schemas = {}
        self._first = None
        self._last = None
        self._run_metadata = dict(run_metadata or {})
        # metadata.yaml custom_data: the run settings (without the scenario) and what close()
        # callers add (the recorder's loss counts)
        self.custom_data = {k: v for k, v in self._run_metadata.items() if k != 'scenario'}
        with self._io():
            self._mcap.start(profile='ros2', library='refuel_ros')
            if self._run_metadata:  # written first: it survives a crash (refuel log repair)
                self._mcap.add_metadata(RUN_METADATA, self._run_metadata)
            self._add_rosbag2_record(self._bag_metadata(placeholder=True))

    def add_topic(self, name, msgtype, qos=None, type_hash=None, schema=None):
        """Register a topic (absolute name) of msgtype; qos is a list of qos_profile() dicts."""
        if name in self._topics:
            return
        qos = qos if qos is not None else [qos_profile()]
        type_hash = type_hash or types.type_hash(msgtype)
        text = schema if schema is not None else types.schema_text(msgtype)
        self._add_channel(name, msgtype, ('ros2msg', text.encode()), 'cdr',
                          {'offered_qos_profiles': qos_yaml(qos), 'topic_type_hash': type_hash},
                          qos)

    def copy_channel(self, channel, schema):
        """Register a channel as another MCAP file holds it: mcap Channel and Schema records
        (schema None for a channel without one), encodings and channel metadata as they are.
        Returns the new channel's id for write_channel: two channels of one topic stay two."""
        metadata = dict(channel.metadata)
        qos = parse_qos(metadata.get('offered_qos_profiles', '')) or []
        return self._add_channel(channel.topic, schema.name if schema else '',
                                 (schema.encoding, schema.data) if schema else None,
                                 channel.message_encoding, metadata, qos)['channel']

    def _add_channel(self, name, msgtype, schema, message_encoding, metadata, qos):
        if schema is not None and (msgtype, schema) not in self._schemas:
            with self._io():
                self._schemas[msgtype, schema] = self._mcap.register_schema(
                    msgtype, schema[0], schema[1])
        with self._io():
            channel = self._mcap.register_channel(
                topic=name, message_encoding=message_encoding,
                schema_id=0 if schema is None else self._schemas[msgtype, schema],
                metadata=metadata)
        type_hash = metadata.get('topic_type_hash', '')
        entry = {'name': name, 'channel': channel, 'type': msgtype, 'qos': qos,
                 'hash': type_hash, 'encoding': message_encoding, 'count': 0}
        self._channels[channel] = entry
        self._topics.setdefault(name, entry)
        return entry

    def write(self, name, t_ns, data, sequence=0, publish_ns=None):
        """Append CDR bytes of a registered topic at log time t_ns (publish time publish_ns,
        by default the same)."""
        self.write_channel(self._topics[name]['channel'], t_ns, data, sequence, publish_ns)

    def write_channel(self, channel, t_ns, data, sequence=0, publish_ns=None):
        """write() by the channel id add_topic or copy_channel made."""
        entry = self._channels[channel]
        with self._io():
            self._mcap.add_message(channel, t_ns, data,
                                   t_ns if publish_ns is None else publish_ns, sequence)
        entry['count'] += 1
        self._first = t_ns if self._first is None else min(self._first, t_ns)
        self._last = t_ns if self._last is None else max(self._last, t_ns)

    def write_steps(self, names, t_ns, payloads):
        """Many steps at once: step i is one message of each topic in names, in that order,
        at t_ns[i] (an int64 array, non-decreasing); payloads[k] is topic k's CDR as an
        (n, size) uint8 array (log/batch.py)."""
        if len(t_ns) == 0:
            return
        topics = [self._topics[name] for name in names]
        channels = [t['channel'] for t in topics]
        rows, sizes = message_rows(channels, t_ns, payloads)
        with self._io():
            self._mcap.add_block(rows.reshape(-1), np.tile(sizes, len(t_ns)),
                                 np.tile(channels, len(t_ns)), np.repeat(t_ns, len(names)))
        for topic in topics:
            topic['count'] += len(t_ns)
        first, last = int(t_ns[0]), int(t_ns[-1])
        self._first = first if self._first is None else min(self._first, first)
        self._last = last if self._last is None else max(self._last, last)

    def add_attachment(self, record):
        """An mcap Attachment record as another file holds it (log repair)."""
        with self._io():
            self._mcap.add_attachment(record.log_time, record.create_time, record.name,
                                      record.media_type, record.data)

    def add_metadata(self, name, values):
        """An MCAP metadata record (name, {str: str}) at this point of the file."""
        with self._io():
            self._mcap.add_metadata(name, {k: str(v) for k, v in values.items()})

    def flush(self):
        """Close the open chunk and push everything to the operating system: a crash after
        this loses nothing written before it (refuel log repair reads whole chunks)."""
        with self._io():
            self._mcap.flush()

    def close(self, metadata_yaml=True):
        """Finish the MCAP file (summary, statistics), push it to the disk and write
        metadata.yaml (not with metadata_yaml=False: the caller writes bag_info()). An error
        names the file it hit: the .mcap may be complete when only metadata.yaml failed."""
        if self._file.closed:
            return
        try:
            self._finish(metadata_yaml)
        finally:
            self._unlock()

    def _finish(self, metadata_yaml):
        info = self._bag_metadata()
        with self._io():
            self._add_rosbag2_record(info)
            self._mcap.finish()
            if self._staged:  # about to replace a file: on the disk before the swap
                self._file.flush()
                os.fsync(self._file.fileno())
            self._file.close()
        if metadata_yaml:
            try:
                write_metadata_yaml(self.path, info)
            except LogWriteError as exc:
                self.failed = (f'{exc}; {self.data_path} is complete (refuel log repair '
                               f'{self.path} writes metadata.yaml again)')
                raise LogWriteError(self.failed) from None

    def abandon(self):
        """Stop writing and close the file as it is (the caller removes it)."""
        if not self._file.closed:
            self._file.close()
        self._unlock()

    def _unlock(self):
        lock.release(self._lock)
        self._lock = None

    def bag_info(self):
        """The BagMetadata fields of what was written (metadata.yaml's content)."""
        return self._bag_metadata()

    def _add_rosbag2_record(self, info):
        self._mcap.add_metadata(ROSBAG2_RECORD, {
            'serialized_metadata': yaml.safe_dump(info, sort_keys=False)})

    @contextmanager
    def _io(self):
        """OSError (disk full, file size limit) -> LogWriteError; the file is then abandoned
        as it is on disk, which `refuel log repair` reads up to the last whole chunk."""
        if self.failed is not None:
            raise LogWriteError(self.failed)
        try:
            yield
        except OSError as exc:
            self.failed = (f'{self.data_path}: writing failed: '
                           f'{exc.strerror or exc}; the log ends there (refuel log repair '
                           f'{self.path} recovers what is on disk)')
            try:
                self._file.close()
            except OSError:
                pass  # its buffer cannot be written either; the fd is closed all the same
            self._unlock()  # the log is finished as it is: a repair may take it
            raise LogWriteError(self.failed) from None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _bag_metadata(self, placeholder=False):
        """BagMetadata v9 fields in rosbag2's order (rosbag2_storage/yaml.hpp encode)."""
        start = _NEVER_NS if placeholder else (self._first or 0)
        duration = 0 if placeholder else (self._last or 0) - start
        count = sum(t['count'] for t in self._channels.values())
        topics = [] if placeholder else self._channels.values()
        return {
            'version': 9,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': t['name'], 'type': t['type'],
                                    'serialization_format': t['encoding'],
                                    'offered_qos_profiles': t['qos'],
                                    'type_description_hash': t['hash']},
                 'message_count': t['count']}
                for t in topics],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{'path': self.file_name,
                       'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': count}],
            'custom_data': dict(self.custom_data),
            'ros_distro': 'kilted',
        }


class BagReader:
    """Read a log written by BagWriter (or any rosbag2 MCAP directory or bare .mcap file)."""

    def __init__(self, path):
        path = Path(path)
        if path.is_dir():
            files = sorted(path.glob('*.mcap'))
            if not files:
                raise RefuelError(f'{path}: no .mcap file in this directory; is it a log?')
            if len(files) > 1:  # a split rosbag2 recording, or a copy: reading one is wrong
                raise RefuelError(f'{path}: {len(files)} .mcap files ({files[0].name}, '
                                  f'{files[1].name}, ...); refuel reads one log file: give '
                                  'the .mcap you mean')
            self.mcap_path = files[0]
        elif path.is_file():  # False for a FIFO or a device
            self.mcap_path = path
        else:
            raise RefuelError(f'{path}: no such log (give a log directory or a .mcap file)')
        self.path = path
        if not self.mcap_path.is_file():  # a FIFO or a device would block or never end
            raise RefuelError(f'{self.mcap_path}: not a regular file')
        with self._open() as f:
            try:
                reader = make_reader(f)
                summary = reader.get_summary()
                self.metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            except Exception as exc:  # noqa: BLE001 - mcap raises many types for bad files
                raise RefuelError(f'{self.mcap_path}: not a complete MCAP file '
                                  f'({type(exc).__name__}: {str(exc)[:80]}); was the writer '
                                  'stopped before it finished (refuel log repair)?') from None
        if summary is None:
            raise RefuelError(f'{self.mcap_path}: MCAP file has no summary section')
        self._check_chunks(summary)
        stats = summary.statistics
        scanned = None  # (counts by channel, first and last log time) when read whole
        if not summary.chunk_indexes or (not summary.metadata_indexes
                                         and (stats is None or stats.metadata_count)):
            scanned = self._scan_unindexed()
        self.topics, self.foreign = {}, {}  # topic -> type; topic -> why it is not decoded
        for c in summary.channels.values():
            schema = summary.schemas.get(c.schema_id)  # id 0: none (MCAP spec)
            self.topics[c.topic] = schema.name if schema else '(no schema)'
            why = _foreign(c, schema)
            if why:
                self.foreign[c.topic] = why
        self.offered_qos = {c.topic: parse_qos(c.metadata.get('offered_qos_profiles', ''))
                            or [] for c in summary.channels.values()}
        if scanned is not None and stats is None:  # the scan's counts and times, exact
            per_channel, self.span_ns = scanned
        else:
            per_channel, self.span_ns = self._per_channel(summary), _span(summary)
        self.counts = {}
        for cid, c in summary.channels.items():
            self.counts[c.topic] = self.counts.get(c.topic, 0) + per_channel.get(cid, 0)

    def _check_chunks(self, summary):
        """Refuse, before inflating anything, a chunk that declares more than a log holds:
        mcap's reader allocates what a chunk declares (a 104 KB file asked for 3 GiB)."""
        big = max((i.uncompressed_size for i in summary.chunk_indexes), default=0)
        if big > CHUNK_MAX:
            raise RefuelError(f'{self.mcap_path}: a chunk declares {big} bytes uncompressed, '
                              f'more than the {CHUNK_MAX >> 20} MiB this reader inflates; '
                              'not read')

    def _scan_unindexed(self):
        """A writer that left out the chunk or metadata indexes: mcap's reader would inflate
        each chunk to its declared size and find no metadata, so the file is read once here
        first, by the bounded reader (stream.py), for its metadata and its chunks' bounds."""
        found, per_channel, first, last = {}, {}, None, None
        with self._open() as f:
            try:
                for record in stream.records(f):
                    if isinstance(record, Metadata):
                        found[record.name] = dict(record.metadata)
                    elif isinstance(record, Message):
                        cid, t = record.channel_id, record.log_time
                        per_channel[cid] = per_channel.get(cid, 0) + 1
                        first = t if first is None else min(first, t)
                        last = t if last is None else max(last, t)
            except stream.DamagedLog as exc:
                raise RefuelError(f'{self.mcap_path}: not read ({exc}); refuel log repair '
                                  'rebuilds its index') from None
        self.metadata = self.metadata or found
        return per_channel, (first or 0, last or 0)

    def _per_channel(self, summary):
        """Messages per channel id: the statistics record, or (a writer without one) the
        chunk indexes' message indexes, counted without inflating a chunk."""
        if summary.statistics is not None:
            return summary.statistics.channel_message_counts
        per_channel = {}
        with self._open() as f:
            for index in summary.chunk_indexes:
                for cid, offset in index.message_index_offsets.items():
                    per_channel[cid] = per_channel.get(cid, 0) + _indexed(f, offset)
        return per_channel

    def decode(self, topic, data, t_ns):
        """The message of one record, or a RefuelError naming the topic and time: a foreign
        encoding, a type this package does not know, bytes that are not that type, or more
        bytes than any message of this package (a 148 KB log of 8 MiB arrays took 1.7 GB)."""
        where = f'{self.mcap_path}: {topic} at log time {t_ns} ns'
        if topic in self.foreign:
            raise RefuelError(f'{where}: not decoded ({self.foreign[topic]})')
        if len(data) > DECODE_MAX:
            raise RefuelError(f'{where}: a message of {len(data)} bytes, more than any this '
                              f'package writes ({DECODE_MAX >> 10} KiB); not decoded')
        try:
            return types.deserialize(data, self.topics[topic])
        except Exception as exc:  # noqa: BLE001 - rosbags raises several types for bad bytes
            raise RefuelError(f'{where}: not a valid {self.topics[topic]} '
                              f'({type(exc).__name__}: {str(exc)[:80]})') from None

    @property
    def scenario_text(self):
        """The scenario YAML the run was made from, or None."""
        return self.metadata.get(RUN_METADATA, {}).get('scenario')

    def _open(self):
        try:
            return open(self.mcap_path, 'rb')
        except OSError as exc:
            raise RefuelError(f'{self.mcap_path}: cannot read: {exc.strerror}') from None

    def raw_messages(self, topics=None):
        """Yield (topic, log_time_ns, cdr_bytes) in log-time order."""
        for topic, log_time, _, data in self.records(topics):
            yield topic, log_time, data

    def records(self, topics=None):
        """Yield (topic, log_time_ns, publish_time_ns, cdr_bytes) in log-time order."""
        with self._open() as f:
            records = make_reader(f).iter_messages(topics=topics)
            while True:
                try:
                    _, channel, message = next(records)
                except StopIteration:
                    return
                except Exception as exc:  # noqa: BLE001 - a damaged chunk mid-file
                    raise RefuelError(f'{self.mcap_path}: damaged data ({type(exc).__name__}:'
                                      f' {str(exc)[:80]})') from None
                yield channel.topic, message.log_time, message.publish_time, message.data

    def messages(self, topics=None):
        """Yield (topic, log_time_ns, decoded message) in log-time order (decode's rules)."""
        for topic, t_ns, data in self.raw_messages(topics):
            yield topic, t_ns, self.decode(topic, data, t_ns)
