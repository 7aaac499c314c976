"""Hostile logs through every offline tool (issue 22): each one is read, or refused in one
line with status 2; never a traceback, never exit 0 writing nothing, never an allocation the
file's size does not justify. The corpus is made here from a real log, with mcap's own
writer (so each file is a well-formed MCAP that lies in one way)."""
import contextlib
import io
import math
import random
import struct

import pytest
from mcap.reader import make_reader
from mcap.writer import IndexType, Writer

from refuel_ros.cli import main
from refuel_ros.log import types

ATTITUDE, RATES = '/refuel/attitude', '/refuel/angular_velocity'


def _read(path):
    """(schemas {id: (name, encoding, data)}, channels {id: (topic, schema_id, encoding,
    metadata)}, messages [(channel id, log time, data)], metadata [(name, dict)])."""
    with open(next(path.glob('*.mcap')), 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {i: (s.name, s.encoding, s.data) for i, s in summary.schemas.items()}
        channels = {i: (c.topic, c.schema_id, c.message_encoding, dict(c.metadata))
                    for i, c in summary.channels.items()}
        messages = [(c.id, m.log_time, m.data) for _, c, m in reader.iter_messages()]
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    return schemas, channels, messages, metadata


def _write(path, schemas, channels, messages, metadata, statistics=True, chunk_size=1 << 20,
           indexes=IndexType.ALL):
    path.mkdir()
    with open(path / f'{path.name}_0.mcap', 'wb') as f:
        writer = Writer(f, chunk_size=chunk_size, use_statistics=statistics,
                        index_types=indexes)
        writer.start(profile='ros2', library='test_hostile_logs')
        ids = {i: writer.register_schema(name, encoding, data)
               for i, (name, encoding, data) in schemas.items()}
        for i, (topic, schema_id, encoding, meta) in channels.items():
            sid = ids.get(schema_id, schema_id)  # an id the writer never gave stays as is
            assert writer.register_channel(topic, encoding, sid, meta) == i
        for channel, t, data in messages:
            writer.add_message(channel, t, data, t)
        for name, values in metadata:
            writer.add_metadata(name, values)
        writer.finish()
    return path


def _topic_id(channels, topic):
    return next(i for i, c in channels.items() if c[0] == topic)


def _set(messages, channels, topic, value):
    """Every message of topic with its numbers (vector or quaternion) set to value."""
    cid = _topic_id(channels, topic)
    msgtype = 'geometry_msgs/msg/QuaternionStamped' if topic == ATTITUDE \
        else 'geometry_msgs/msg/Vector3Stamped'
    out = []
    for k, (c, t, data) in enumerate(messages):
        if c == cid and k % 3 == 0:
            msg = types.deserialize(data, msgtype)
            inner = msg.quaternion if topic == ATTITUDE else msg.vector
            inner.x = value
            data = types.serialize(msg, msgtype)
        out.append((c, t, data))
    return out


def _record(metadata, **changes):
    """The refuel_ros record with keys changed (None: removed)."""
    out = []
    for name, values in metadata:
        if name == 'refuel_ros':
            values = dict(values)
            for key, value in changes.items():
                values.pop(key, None) if value is None else values.__setitem__(key, value)
        out.append((name, values))
    return out


def _declare_chunk(path, size):
    """Make the first chunk index declare `size` bytes uncompressed (a decompression bomb's
    header: mcap's reader allocates what is declared)."""
    mcap = next(path.glob('*.mcap'))
    raw = bytearray(mcap.read_bytes())
    with open(mcap, 'rb') as f:
        index = make_reader(f).get_summary().chunk_indexes[0]
    head = struct.pack('<QQQQ', index.message_start_time, index.message_end_time,
                       index.chunk_start_offset, index.chunk_length)
    at = raw.index(head) + len(head)
    at += 4 + struct.unpack_from('<I', raw, at)[0] + 8  # offsets map, message index length
    at += 4 + struct.unpack_from('<I', raw, at)[0] + 8  # compression, compressed size
    struct.pack_into('<Q', raw, at, size)
    mcap.write_bytes(bytes(raw))
    return path


def _without_summary(path):
    """The file as a writer leaves it that stops after DataEnd: a footer that points at no
    summary (every record readable, yet no tool but repair can open it)."""
    mcap = next(path.glob('*.mcap'))
    raw = mcap.read_bytes()
    with open(mcap, 'rb') as f:
        f.seek(-(8 + 1 + 8 + 20), 2)
        footer = f.read(1 + 8 + 20)
    start = struct.unpack_from('<Q', footer, 9)[0]
    mcap.write_bytes(raw[:start] + b'\x02' + struct.pack('<QQQI', 20, 0, 0, 0) + raw[-8:])
    return path


@pytest.fixture(scope='module')
def good(tmp_path_factory):
    out = tmp_path_factory.mktemp('good') / 'good'
    assert main(['simulate', 'centaur_10', '--duration', '20', '--out', str(out)]) == 0
    return out


@pytest.fixture(scope='module')
def corpus(good, tmp_path_factory):
    root = tmp_path_factory.mktemp('hostile_logs')
    schemas, channels, messages, metadata = _read(good)
    rng = random.Random(22)
    att = _topic_id(channels, ATTITUDE)
    foreign = dict(channels)
    made = {
        'no_statistics': dict(statistics=False),
        'no_indexes': dict(indexes=IndexType.NONE),
        'no_statistics_no_indexes': dict(statistics=False, indexes=IndexType.NONE),
        'late_message_sim_node': dict(  # a sim_node run record and one message 28 h late
            metadata=_record(metadata, generator='sim_node', rate_hz='100'),
            messages=messages + [(att, 10 ** 14, messages[-1][2])]),
        'schema_id_0': dict(channels={i: (c[0], 0, c[2], c[3]) for i, c in channels.items()}),
        'empty_payloads': dict(messages=[(c, t, b'') for c, t, _ in messages]),
        'random_payloads': dict(messages=[(c, t, rng.randbytes(len(d)))
                                          for c, t, d in messages]),
        'rate_fast': dict(metadata=_record(metadata, rate='fast')),
        'rate_zero': dict(metadata=_record(metadata, rate='0')),
        'rate_missing': dict(metadata=_record(metadata, rate=None)),
        'no_messages': dict(messages=[]),
        'rosbag2_record_aliased': dict(metadata=[
            (n, {'serialized_metadata': 'a: &a [x, x]\nb: [*a, *a]\n'} if n == 'rosbag2' else v)
            for n, v in metadata]),
        'only_clock': dict(messages=[m for m in messages
                                     if channels[m[0]][0] == '/clock']),
        'nan_values': dict(messages=_set(messages, channels, RATES, math.nan)),
        'inf_values': dict(messages=_set(messages, channels, RATES, math.inf)),
        'huge_values': dict(messages=_set(messages, channels, RATES, 1.7e308)),
        'subnormal_values': dict(messages=_set(messages, channels, ATTITUDE, 5e-324)),
        'time_2_63': dict(messages=messages + [(att, 2 ** 63 - 1, messages[-1][2])]),
        'time_2_63_no_indexes': dict(messages=messages + [(att, 2 ** 63 - 1, messages[-1][2])],
                                     statistics=False, indexes=IndexType.NONE),
        'eight_mib_messages': dict(messages=[(att, k, bytes(8 << 20)) for k in range(48)]),
    }
    foreign[att] = (ATTITUDE, 900, 'json', {})
    made['foreign_json'] = dict(
        schemas={**schemas, 900: ('Attitude', 'jsonschema', b'{}')}, channels=foreign,
        messages=[(c, t, b'{"w": 1}' if c == att else d) for c, t, d in messages])
    clock = _topic_id(channels, '/clock')
    made['foreign_clock'] = dict(
        schemas={**schemas, 902: ('Clock', 'jsonschema', b'{}')},
        channels={**channels, clock: ('/clock', 902, 'json', {})},
        messages=[(c, t, b'{}' if c == clock else d) for c, t, d in messages])
    unknown = dict(channels)
    unknown[att] = (ATTITUDE, 901, 'cdr', {})
    made['unknown_type'] = dict(
        schemas={**schemas, 901: ('foo_msgs/msg/Bar', 'ros2msg', b'float64 x')},
        channels=unknown)
    paths = {}
    for case, changes in made.items():
        parts = dict(schemas=schemas, channels=channels, messages=messages, metadata=metadata)
        parts.update({k: v for k, v in changes.items() if k in parts})
        extra = {k: v for k, v in changes.items() if k not in parts}
        paths[case] = _write(root / case, **parts, **extra)
    paths['chunk_declares_3_gib'] = _declare_chunk(
        _write(root / 'bomb', schemas, channels, messages, metadata), 3 << 30)
    paths['no_summary'] = _without_summary(
        _write(root / 'no_summary', schemas, channels, messages, metadata))
    return paths


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


TOOLS = {
    'info': lambda log, out, good: ['info', str(log)],
    'plot': lambda log, out, good: ['plot', str(log), '--out', str(out)],
    'compare': lambda log, out, good: ['compare', str(good), str(log)],  # numbers; plot draws
    'resim': lambda log, out, good: ['resim', str(log)],
    'export': lambda log, out, good: ['export', str(log), '--csv', str(out)],
}
REFUSED = {  # (case, tool) -> what the one line says
    ('schema_id_0', 'plot'): None, ('empty_payloads', 'plot'): 'not a valid',
    ('random_payloads', 'resim'): 'not a valid', ('rate_fast', 'resim'): "rate is 'fast'",
    ('rate_zero', 'resim'): "rate is '0'", ('rate_missing', 'resim'): 'rate is missing',
    ('no_messages', 'resim'): 'no recorded output', ('no_messages', 'plot'): 'no topic',
    ('only_clock', 'export'): 'no topic', ('only_clock', 'plot'): 'no topic',
    ('foreign_json', 'resim'): 'not decoded',
    ('unknown_type', 'resim'): 'not decoded',
    ('eight_mib_messages', 'plot'): 'more than any this package writes',
    ('no_summary', 'info'): 'no summary section',
    ('chunk_declares_3_gib', 'info'): 'declares 3221225472 bytes uncompressed',
    ('late_message_sim_node', 'resim'): 'not one run recorded step by step',
    ('chunk_declares_3_gib', 'resim'): 'declares 3221225472 bytes uncompressed',
}


# cases that differ from the good log only in what resim, repair or replay read: drawn once
RECORD_ONLY = ('rate_fast', 'rate_zero', 'rate_missing', 'late_message_sim_node',
               'rosbag2_record_aliased')


CASES = ('chunk_declares_3_gib', 'eight_mib_messages', 'empty_payloads', 'foreign_clock',
         'foreign_json', 'huge_values', 'inf_values', 'late_message_sim_node', 'nan_values',
         'no_indexes', 'no_messages', 'no_statistics', 'no_statistics_no_indexes',
         'no_summary', 'only_clock', 'random_payloads', 'rate_fast', 'rate_missing',
         'rate_zero', 'rosbag2_record_aliased', 'schema_id_0', 'subnormal_values',
         'time_2_63', 'time_2_63_no_indexes', 'unknown_type')


def test_the_corpus_is_every_case(corpus):
    assert sorted(corpus) == sorted(CASES)


RUNS = [(tool, case) for tool in sorted(TOOLS) for case in CASES
        if not (tool in ('plot', 'compare') and case in RECORD_ONLY[1:])]


@pytest.mark.parametrize('tool, case', RUNS)
def test_every_offline_tool_reads_or_refuses_each_hostile_log_in_one_line(
        corpus, good, tool, case, tmp_path):
    """One (tool, log) a test, so that the suite's workers share the drawing."""
    out = tmp_path / case
    status, stdout, stderr = _run(TOOLS[tool](corpus[case], out, good))
    where = f'{case}, {tool}: status {status}\n{stdout[-500:]}\n{stderr[-2000:]}'
    assert status in (0, 2) and 'Traceback' not in stderr, where
    if status == 2:
        lines = stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith('refuel: error: '), where
    else:  # 0: it wrote what it was asked, and warned of nothing (numpy's noise)
        assert not stderr.strip(), where
        assert tool not in ('plot', 'export') or any(out.iterdir()), where
    said = REFUSED.get((case, tool), '')
    if said != '':
        assert status == 2 and (said is None or said in stderr), where


def test_nan_where_a_number_was_recorded_is_a_deviation_not_zero(corpus):
    status, stdout, _ = _run(['resim', str(corpus['nan_values'])])
    assert status == 1 or 'inf' in stdout, stdout  # a deviation, said as such


@pytest.mark.parametrize('case', ['no_statistics', 'no_statistics_no_indexes'])
def test_a_log_without_statistics_is_counted_from_its_index_or_a_scan(corpus, good, case):
    """Without statistics and indexes every count was 0 (and replay's span check passed)."""
    status, stdout, _ = _run(['info', str(corpus[case])])
    assert status == 0
    assert stdout.split('\n', 2)[2] == _run(['info', str(good)])[1].split('\n', 2)[2]


def test_a_log_without_a_summary_is_rebuilt_by_repair_not_called_complete(corpus, tmp_path):
    """It was "complete; nothing to repair" while every other tool refused it."""
    import shutil
    log = tmp_path / 'no_summary'
    shutil.copytree(corpus['no_summary'], log)
    status, stdout, _ = _run(['log', 'repair', str(log)])
    assert status == 0 and 'rebuilt with' in stdout, stdout
    assert _run(['info', str(log)])[0] == 0
    assert sorted(p.name for p in log.iterdir()) == [
        'metadata.yaml', 'no_summary_0.mcap', 'no_summary_0.mcap.broken']


def test_replay_refuses_a_log_spanning_centuries_at_once(corpus):
    """A message at 2**63 - 1 ns made replay_node wait for ever before it."""
    from refuel_ros.errors import RefuelError
    from refuel_ros.log import BagReader
    from refuel_ros.ros.replay_node import _check_span
    _check_span(BagReader(corpus['no_statistics']))
    for case in ('time_2_63', 'time_2_63_no_indexes'):
        with pytest.raises(RefuelError, match=r'span 9\.22e\+09 s .* not replayed'):
            _check_span(BagReader(corpus[case]))


@pytest.mark.ros
@pytest.mark.parametrize('case', ['foreign_json', 'unknown_type', 'schema_id_0',
                                  'foreign_clock'])
def test_replay_leaves_out_what_it_cannot_publish_and_replays_the_rest(corpus, case,
                                                                       ros_context):
    """A foreign encoding, an unknown type or a missing schema was an internal error
    (ValueError, ModuleNotFoundError, KeyError): such a topic is left out, said in one
    warning; a log with nothing left is one line."""
    from rclpy.parameter import Parameter
    from refuel_ros.errors import RefuelError
    from refuel_ros.ros.replay_node import ReplayNode
    overrides = [Parameter('log', value=str(corpus[case])), Parameter('rate', value=1e6)]
    if case == 'schema_id_0':  # every channel without a schema: nothing to replay
        with pytest.raises(RefuelError, match='no topic to replay'):
            ReplayNode(context=ros_context, parameter_overrides=overrides)
        return
    replay = ReplayNode(context=ros_context, parameter_overrides=overrides)
    try:
        if case == 'foreign_clock':  # a clock built from the log times instead
            assert replay._synthetic_clock and '/clock' in replay.pubs
        else:
            assert ATTITUDE not in replay.pubs and RATES in replay.pubs
        while not replay.done:
            replay.tick()
        assert replay.published == replay.total > 0
    finally:
        replay.destroy_node()


def test_a_log_without_indexes_is_read_by_a_bounded_scan(corpus):
    """No chunk or metadata index: the run record was not found ("no refuel_ros scenario
    record") and mcap's reader would inflate each chunk to its declared size."""
    status, stdout, stderr = _run(['resim', str(corpus['no_indexes'])])
    assert status == 0 and 'largest deviation 0.000e+00' in stdout, stdout + stderr


def test_repair_says_why_an_aliased_rosbag2_record_gives_no_metadata_yaml(corpus, tmp_path):
    import shutil
    log = tmp_path / 'aliased'
    shutil.copytree(corpus['rosbag2_record_aliased'], log)
    status, _, stderr = _run(['log', 'repair', str(log)])
    assert status == 2 and 'its rosbag2 record is not metadata a log may hold' in stderr
    assert not (log / 'metadata.yaml').exists()


def test_a_directory_of_two_mcap_files_is_refused_not_half_read(good, tmp_path):
    """A split recording (NAME_0.mcap, NAME_1.mcap) was read as its first file alone."""
    import shutil
    log = tmp_path / 'split'
    shutil.copytree(good, log)
    shutil.copy(log / 'good_0.mcap', log / 'good_1.mcap')
    status, _, stderr = _run(['info', str(log)])
    assert status == 2 and '2 .mcap files (good_0.mcap, good_1.mcap' in stderr, stderr
    assert _run(['info', str(log / 'good_1.mcap')])[0] == 0  # one named file is read
