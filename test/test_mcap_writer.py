"""Our MCAP writer against the mcap library's: the same calls give the same file, byte for
byte, whether messages come one by one or in blocks, across chunk boundaries, flushes and
metadata and attachment records written while a chunk is open."""
import io
import random

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from refuel_ros.log.mcap_writer import MESSAGE_HEAD_BYTES, McapWriter


def _script(seed, n_steps=3000):
    """A random but reproducible sequence of writer calls."""
    rng = random.Random(seed)
    calls = [('start',), ('schema', 'a/msg/A', b'int32 x\n'), ('schema', 'b/msg/B', b'')]
    for k in range(1, 5):
        calls.append(('channel', f'/topic{k}', 1 + k % 2, {'k': str(k)}))
    t = 1_000_000_000
    for step in range(n_steps):
        t += rng.choice((0, 1, 10_000_000))
        block = [(k, t + rng.choice((0, 0, -5)), rng.randbytes(8 + 8 * (k % 3)))
                 for k in range(1, 5) if rng.random() < 0.9]
        calls.append(('block', block))
        if rng.random() < 0.003:
            calls.append(('metadata', f'm{step}', {'step': str(step)}))
        if rng.random() < 0.002:
            calls.append(('attachment', t, t - 3, f'a{step}.bin', 'application/octet-stream',
                          rng.randbytes(rng.choice((0, 5, 3000)))))
        if rng.random() < 0.002:
            calls.append(('flush',))
        if step == n_steps // 2:
            calls.append(('channel', '/late', 2, {}))
    calls.append(('finish',))
    return calls


def _library(calls, chunk_size):
    out = io.BytesIO()
    w = Writer(out, chunk_size=chunk_size, compression=CompressionType.ZSTD)
    for call in calls:
        _apply_library(w, call)
    return out.getvalue()


def _apply_library(w, call):
    kind = call[0]
    if kind == 'start':
        w.start(profile='ros2', library='refuel_ros')
    elif kind == 'schema':
        w.register_schema(name=call[1], encoding='ros2msg', data=call[2])
    elif kind == 'channel':
        w.register_channel(topic=call[1], message_encoding='cdr', schema_id=call[2],
                           metadata=call[3])
    elif kind == 'block':
        for channel, t, data in call[1]:
            w.add_message(channel_id=channel, log_time=t, publish_time=t + 7, data=data,
                          sequence=3)
    elif kind == 'metadata':
        w.add_metadata(call[1], call[2])
    elif kind == 'attachment':
        w.add_attachment(log_time=call[1], create_time=call[2], name=call[3],
                         media_type=call[4], data=call[5])
    elif kind == 'flush':
        w.flush()
    elif kind == 'finish':
        w.finish()


def _ours(calls, chunk_size, blocks):
    out = io.BytesIO()
    w = McapWriter(out, chunk_size=chunk_size)
    for call in calls:
        if call[0] == 'block' and blocks:
            _add_block(w, call[1])
        elif call[0] == 'block':
            for channel, t, data in call[1]:
                w.add_message(channel, t, data, t + 7, 3)
        elif call[0] == 'start':
            w.start(profile='ros2', library='refuel_ros')
        elif call[0] == 'schema':
            w.register_schema(call[1], 'ros2msg', call[2])
        elif call[0] == 'channel':
            w.register_channel(call[1], 'cdr', call[2], call[3])
        elif call[0] == 'metadata':
            w.add_metadata(call[1], call[2])
        elif call[0] == 'attachment':
            w.add_attachment(*call[1:])
        elif call[0] == 'flush':
            w.flush()
        else:
            w.finish()
    return out.getvalue()


def _add_block(w, messages):
    """Message records built by hand (what log/batch.py builds with numpy)."""
    import struct
    records = b''.join(struct.pack('<BQHIQQ', 5, 22 + len(d), c, 3, t, t + 7) + d
                       for c, t, d in messages)
    w.add_block(np.frombuffer(records, dtype=np.uint8),
                np.array([MESSAGE_HEAD_BYTES + len(d) for _, _, d in messages]),
                np.array([c for c, _, _ in messages]), np.array([t for _, t, _ in messages]))


@pytest.mark.parametrize('seed, chunk_size', [(1, 1 << 20), (2, 4096), (3, 100), (4, 1)])
@pytest.mark.parametrize('blocks', [False, True])
def test_same_file_as_the_mcap_library_byte_for_byte(seed, chunk_size, blocks):
    calls = _script(seed)
    expected = _library(calls, chunk_size)
    got = _ours(calls, chunk_size, blocks)
    assert got == expected
    summary = make_reader(io.BytesIO(got)).get_summary()
    assert summary.statistics.message_count == sum(
        len(c[1]) for c in calls if c[0] == 'block')
    assert len(summary.attachment_indexes) == sum(c[0] == 'attachment' for c in calls) > 0


def test_an_empty_file_matches_too():
    calls = [('start',), ('schema', 'a/msg/A', b'x'), ('channel', '/a', 1, {}), ('finish',)]
    assert _ours(calls, 1 << 20, True) == _library(calls, 1 << 20)
