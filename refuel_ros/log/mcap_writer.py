"""An MCAP writer that writes what mcap.writer.Writer (mcap 1.6, its defaults: zstd chunks,
every index, statistics, summary offsets, summary CRC, no data CRC) writes, byte for byte,
and also takes blocks of many pre-encoded messages at once (``add_block``).

Why not the library's writer: it builds a Message object and packs its fields one call at a
time, ≈ 5 µs per message, the larger part of an offline run; a block of fixed-size records
built with numpy (log/batch.py) costs a fraction of that. The summary records (schemas,
channels, statistics, indexes, footer) are written with the library's own record classes, so
the file layout stays its layout; test_mcap_writer.py compares whole files with its output.
"""
import struct
import zlib
from collections import OrderedDict

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment, AttachmentIndex, Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata,
    MetadataIndex, Schema, Statistics, SummaryOffset)
from mcap.writer import MCAP0_MAGIC

_MESSAGE_HEAD = struct.Struct('<BQHIQQ')  # opcode, length, channel, sequence, log, publish
MESSAGE_HEAD_BYTES = _MESSAGE_HEAD.size  # 31


class McapWriter:
    """Write one MCAP file to a binary stream: start(), register_schema/channel,
    add_message/add_block, add_metadata, flush() (closes the open chunk), finish()."""

    def __init__(self, stream, chunk_size=1024 * 1024):
        self._stream = stream
        self.chunk_size = chunk_size
        self._schemas = OrderedDict()
        self._channels = OrderedDict()
        self._chunk_indexes = []
        self._metadata_indexes = []
        self._attachment_indexes = []
        self._counts = {}  # channel -> messages, in order of each channel's first message
        self._count = 0
        self._start = 0
        self._end = 0
        self._chunk_count = 0
        self._metadata_count = 0
        self._new_chunk()

    # ----------------------------------------------------------------------------- records

    def start(self, profile='', library=''):
        self._stream.write(MCAP0_MAGIC)
        self._write_record(Header(profile, library))

    def register_schema(self, name, encoding, data):
        schema_id = len(self._schemas) + 1
        schema = Schema(id=schema_id, data=data, encoding=encoding, name=name)
        self._schemas[schema_id] = schema
        self._chunk_record(schema)
        return schema_id

    def register_channel(self, topic, message_encoding, schema_id, metadata=None):
        channel_id = len(self._channels) + 1
        channel = Channel(id=channel_id, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata=dict(metadata or {}))
        self._channels[channel_id] = channel
        self._chunk_record(channel)
        return channel_id

    def add_message(self, channel_id, log_time, data, publish_time, sequence=0):
        self._note_messages(channel_id, log_time, log_time, 1)
        index = self._index.setdefault(channel_id, ([], [], []))
        index[0].append(log_time)
        index[1].append(len(self._chunk))
        self._chunk += _MESSAGE_HEAD.pack(Opcode.MESSAGE, 22 + len(data), channel_id, sequence,
                                          log_time, publish_time)
        self._chunk += data
        self._chunk_messages += 1
        if len(self._chunk) > self.chunk_size:
            self._finalize_chunk()

    def add_block(self, data, sizes, channels, log_times):
        """Append n whole Message records laid end to end in ``data`` (uint8), record k of
        ``sizes[k]`` bytes on channel ``channels[k]`` at ``log_times[k]``; chunks close where
        add_message one by one would close them."""
        ends = np.cumsum(sizes, dtype=np.int64)
        starts = ends - np.asarray(sizes, dtype=np.int64)
        n, i = len(ends), 0
        while i < n:
            base = len(self._chunk) - int(starts[i])  # chunk position of data offset 0
            full = int(np.searchsorted(ends, self.chunk_size - base, side='right'))
            stop = min(full, n - 1) + 1  # the message that crosses the limit goes in
            self._take(data, starts[i:stop] + base, channels[i:stop], log_times[i:stop],
                       int(starts[i]), int(ends[stop - 1]))
            if full < n:
                self._finalize_chunk()
            i = stop

    def add_metadata(self, name, values):
        self._metadata_count += 1
        offset = self._stream.tell()
        length = self._write_record(Metadata(name=name, metadata=values))
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=length, name=name))

    def add_attachment(self, log_time, create_time, name, media_type, data):
        """An attachment record, outside any chunk, indexed in the summary (the library's
        add_attachment: log repair copies a foreign file's attachments)."""
        offset = self._stream.tell()
        length = self._write_record(Attachment(create_time=create_time, log_time=log_time,
                                               name=name, media_type=media_type, data=data))
        self._attachment_indexes.append(AttachmentIndex(
            offset=offset, length=length, create_time=create_time, log_time=log_time,
            data_size=len(data), name=name, media_type=media_type))

    def flush(self):
        """Close the open chunk (if it holds a message) and push everything to the OS."""
        self._finalize_chunk()
        self._stream.flush()

    def finish(self):
        """Close the last chunk, write DataEnd, the summary and the footer."""
        self._finalize_chunk()
        self._write_record(DataEnd(0))
        summary_start = self._stream.tell()
        summary = RecordBuilder()
        offsets = []

        def group(opcode, records):
            start = summary.count
            for record in records:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=summary.count - start))
        group(Opcode.SCHEMA, self._schemas.values())
        group(Opcode.CHANNEL, self._channels.values())
        group(Opcode.STATISTICS, [self._statistics()])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, self._attachment_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 20, summary_start, offset_start),
                         zlib.crc32(data))
        self._stream.write(data)
        self._write_record(Footer(summary_start=summary_start,
                                  summary_offset_start=offset_start, summary_crc=crc))
        self._stream.write(MCAP0_MAGIC)

    # ----------------------------------------------------------------------------- chunks

    def _new_chunk(self):
        self._chunk = bytearray()
        self._chunk_messages = 0
        self._chunk_start = 0
        self._chunk_end = 0
        self._index = {}  # channel -> (log times, offsets, blocks of (times, offsets))

    def _chunk_record(self, record):
        builder = RecordBuilder()
        record.write(builder)
        self._chunk += builder.end()
        if len(self._chunk) > self.chunk_size:
            self._finalize_chunk()

    def _take(self, data, offsets, channels, times, first, last):
        for channel in dict.fromkeys(channels.tolist()):  # in order of first appearance
            mask = channels == channel
            self._note_messages(channel, int(times[mask].min()), int(times[mask].max()),
                                int(mask.sum()))
            self._index.setdefault(channel, ([], [], []))[2].append(
                (times[mask], offsets[mask]))
        self._chunk += memoryview(data)[first:last]
        self._chunk_messages += len(offsets)

    def _note_messages(self, channel, t_min, t_max, count):
        if self._count == 0:
            self._start = t_min
        self._start = min(self._start, t_min)
        self._end = max(self._end, t_max)
        self._count += count
        self._counts[channel] = self._counts.get(channel, 0) + count
        if self._chunk_messages == 0 and not self._index:
            self._chunk_start = t_min
        self._chunk_start = min(self._chunk_start, t_min)
        self._chunk_end = max(self._chunk_end, t_max)

    def _finalize_chunk(self):
        if self._chunk_messages == 0:
            return
        self._chunk_count += 1
        raw = bytes(self._chunk)
        compressed = zstandard.compress(raw)
        chunk = Chunk(compression='zstd', data=compressed, message_start_time=self._chunk_start,
                      message_end_time=self._chunk_end, uncompressed_crc=zlib.crc32(raw),
                      uncompressed_size=len(raw))
        chunk_offset = self._stream.tell()
        chunk_length = self._write_record(chunk)
        index_start = self._stream.tell()
        index_offsets = {}
        parts = []
        for channel, (times, offsets, blocks) in self._index.items():
            index_offsets[channel] = index_start + sum(len(p) for p in parts)
            parts.append(_message_index(channel, times, offsets, blocks))
        self._stream.write(b''.join(parts))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=self._chunk_start, message_end_time=self._chunk_end,
            chunk_start_offset=chunk_offset, chunk_length=chunk_length,
            message_index_offsets=index_offsets,
            message_index_length=sum(len(p) for p in parts), compression='zstd',
            compressed_size=len(compressed), uncompressed_size=len(raw)))
        self._new_chunk()

    # ----------------------------------------------------------------------------- plumbing

    def _statistics(self):
        return Statistics(
            message_count=self._count, schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=len(self._attachment_indexes),
            metadata_count=self._metadata_count, chunk_count=self._chunk_count,
            message_start_time=self._start, message_end_time=self._end,
            channel_message_counts=dict(self._counts))

    def _write_record(self, record):
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._stream.write(data)
        return len(data)


def _message_index(channel, times, offsets, blocks):
    """A MessageIndex record: (log time, chunk offset) of each message, in offset order."""
    all_times = [np.asarray(times, dtype=np.uint64)] + [b[0].astype(np.uint64) for b in blocks]
    all_offsets = [np.asarray(offsets, dtype=np.uint64)] + [b[1].astype(np.uint64)
                                                            for b in blocks]
    t, o = np.concatenate(all_times), np.concatenate(all_offsets)
    order = np.argsort(o, kind='stable')
    pairs = np.empty((len(o), 2), dtype='<u8')
    pairs[:, 0], pairs[:, 1] = t[order], o[order]
    body = pairs.tobytes()
    return struct.pack('<BQHI', Opcode.MESSAGE_INDEX, 6 + len(body), channel, len(body)) + body


def message_rows(channels, log_times, payloads):
    """Message records for n steps of one message per channel: (n, bytes per step) uint8,
    step i holding channels[k]'s record with payloads[k][i] (a (n, size_k) uint8 array) at
    log_times[i] (publish time the same, sequence 0), in the order of channels; and the
    record sizes of one step."""
    n = len(log_times)
    sizes = [MESSAGE_HEAD_BYTES + p.shape[1] for p in payloads]
    rows = np.zeros((n, sum(sizes)), dtype=np.uint8)
    col = 0
    for channel, size, payload in zip(channels, sizes, payloads):
        rows[:, col] = Opcode.MESSAGE
        rows[:, col + 1:col + 9].view('<u8')[:, 0] = size - 9  # record length after it
        rows[:, col + 9:col + 11].view('<u2')[:, 0] = channel
        rows[:, col + 15:col + 23].view('<u8')[:, 0] = log_times
        rows[:, col + 23:col + 31].view('<u8')[:, 0] = log_times
        rows[:, col + MESSAGE_HEAD_BYTES:col + size] = payload
        col += size
    return rows, sizes
