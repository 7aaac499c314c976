"""Reading an MCAP file record by record, in file order, within a fixed memory bound.

mcap's StreamReader inflates a chunk to whatever size its header declares (a 104 KB file
with one 3 GiB chunk took 6 GB), so chunks are taken whole (``emit_chunks``) and broken up
here: the declared uncompressed size is checked against MAX_RECORD_BYTES first, the output of
the decompressor is capped at that size, and the chunk's CRC is checked. A file that is
truncated or damaged part-way yields its good records, then raises DamagedLog, so a caller
that salvages (``refuel log repair``) keeps everything before the damage.
"""
import io
import struct
import zlib

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, Schema
from mcap.stream_reader import StreamReader

# Largest record (a chunk, compressed or not) read into memory. Our chunks are 1 MiB and
# rosbag2's 768 KiB; Foxglove's writers default to 1 MiB or less.
MAX_RECORD_BYTES = 256 << 20

_IN_CHUNK = {Opcode.CHANNEL: Channel, Opcode.SCHEMA: Schema}


class DamagedLog(Exception):
    """The file stops being readable here (truncated, corrupt or over a bound)."""


class OverLimit(DamagedLog):
    """Reading stops at a bound of this reader, not at damage: the file may be whole."""


def records(stream, limit=MAX_RECORD_BYTES):
    """Yield every record of the MCAP file open in binary stream, chunks broken up into
    their Schema, Channel and Message records. Raises DamagedLog where reading stops."""
    reader = StreamReader(stream, skip_magic=False, emit_chunks=True, record_size_limit=limit)
    iterator = reader.records
    while True:
        try:
            record = next(iterator)
        except StopIteration:
            return
        except Exception as exc:  # noqa: BLE001 - mcap raises many types for bad bytes
            raise DamagedLog(_reason(exc)) from None
        if isinstance(record, Chunk):
            yield from chunk_records(record, limit)
        else:
            yield record


def chunk_records(chunk, limit=MAX_RECORD_BYTES):
    """The Schema, Channel and Message records of one chunk (others are skipped), all or
    none: the chunk is walked whole first (its Schema and Channel records read), then its
    messages are made one at a time in a second walk (a list of them took about nine times
    the chunk's size for 16-byte messages)."""
    data = _inflate(chunk, limit)
    definitions = _walk(data)  # raises DamagedLog before anything is yielded
    stream, end = ReadDataStream(io.BytesIO(data)), len(data)
    while stream.count < end:
        start = stream.count
        opcode, length = stream.read1(), stream.read8()
        if opcode == Opcode.MESSAGE:
            yield Message.read(stream, length)
        else:
            if start in definitions:
                yield definitions[start]
            stream.read(length)


def _walk(data):
    """Check a chunk's layout; returns {position: Schema or Channel record}."""
    stream, end = ReadDataStream(io.BytesIO(data)), len(data)
    definitions = {}
    try:
        while stream.count < end:
            start = stream.count
            opcode, length = stream.read1(), stream.read8()
            if length > end - stream.count:
                raise DamagedLog(f'a record of {length} bytes overruns its chunk')
            if opcode == Opcode.MESSAGE and length < 22:  # ids, sequence and two times
                raise DamagedLog(f'a message record of {length} bytes')
            if opcode in _IN_CHUNK:
                body = stream.count
                definitions[start] = _IN_CHUNK[opcode].read(stream)
                if stream.count - body > length:
                    raise DamagedLog('a record longer than it declares')
                stream.read(length - (stream.count - body))
            else:
                stream.read(length)
    except (struct.error, ValueError, UnicodeDecodeError, EOFError) as exc:
        raise DamagedLog(f'a damaged record inside a chunk ({_reason(exc)})') from None
    return definitions


def _inflate(chunk, limit):
    size = chunk.uncompressed_size
    if size > limit:
        raise OverLimit(f'a chunk declares {size} bytes uncompressed, more than the '
                        f'{limit >> 20} MiB any chunk may hold here')
    if chunk.compression == 'zstd':
        try:
            with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(chunk.data)) as r:
                data = r.read(size + 1)  # never more than the declared size and a byte
        except zstandard.ZstdError as exc:
            raise DamagedLog(f'a chunk does not decompress ({exc})') from None
    elif chunk.compression == '':
        data = chunk.data
    else:
        raise OverLimit(f'a chunk compressed with {chunk.compression!r}, which this reader '
                        'does not take (zstd or none)')
    if len(data) != size:
        raise DamagedLog(f'a chunk holds {len(data)} bytes, not the {size} it declares')
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise DamagedLog('a chunk fails its CRC check')
    return data


def _reason(exc):
    return f'{type(exc).__name__}: {str(exc)[:80]}'
