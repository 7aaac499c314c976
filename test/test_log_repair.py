"""refuel log repair never destroys a copy that holds data (issue 22, data loss first).

Each reproduction of the issue is here: a repair that fails on a full disk, a repair run again
after that, a repair that crashed part-way, Ctrl-C during a repair. And what a repair keeps:
the original file byte for byte when only its summary was lost, publish times, sequence
numbers, reset marks and foreign encodings.
"""
import hashlib
import os
import resource
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Schema

from refuel_ros.simulation import Simulator
from refuel_ros.errors import LogWriteError, RefuelError
from refuel_ros.log import BagReader, BagWriter, write_trajectory
from refuel_ros.log.metadata import load_yaml
from refuel_ros.log.repair import describe, repair
from refuel_ros.log.stream import DamagedLog, records
from refuel_ros.scenario import load_scenario


def _killed(bag):
    """What a writer killed now leaves: its chunks on disk, no summary, the directory's lock
    dropped (the kernel drops it when a process dies)."""
    bag.flush()
    bag.abandon()


@pytest.fixture(scope='module')
def complete_log(tmp_path_factory):
    """A finished offline log of 200 s of Orbital Express (34 219 messages, 2.3 MB)."""
    scenario = load_scenario('oe_astro_nextsat')
    path = tmp_path_factory.mktemp('logs') / 'oe'
    write_trajectory(path, Simulator(scenario).advance(200.0, 0.1), scenario)
    return path


def _mcap(path):
    return next(Path(path).glob('*.mcap'))


def _copy(log, to, cut=None):
    """log's directory at to, its .mcap cut to `cut` bytes (None: whole) and no metadata.yaml."""
    to.mkdir()
    data = _mcap(log).read_bytes()
    (to / _mcap(log).name).write_bytes(data if cut is None else data[:cut])
    return to


def _data_end(data):
    """Where the summary begins (the file without it is what a killed writer leaves when the
    last chunk reached the disk): the footer says, less the 13-byte DataEnd record."""
    summary_start = struct.unpack('<Q', data[-8 - 29 + 9:-8 - 29 + 17])[0]
    return summary_start - 13


def _messages(path):
    """(topic, log time, publish time, sequence, data) of every message, in file order."""
    with open(path, 'rb') as f:
        reader = make_reader(f)
        return [(c.topic, m.log_time, m.publish_time, m.sequence, m.data)
                for _, c, m in reader.iter_messages(log_time_order=False)]


def _digest(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _files(log):
    return sorted(p.name for p in Path(log).iterdir())


def test_a_log_cut_after_its_last_chunk_is_rebuilt_byte_for_byte(complete_log, tmp_path):
    """The writer's own bytes come back: the same chunks, indexes, metadata records and
    summary; metadata.yaml too. The cut file is kept as .broken, unchanged."""
    data = _mcap(complete_log).read_bytes()
    cut = _copy(complete_log, tmp_path / 'cut', _data_end(data))
    before = _digest(_mcap(cut))
    result = repair(cut)
    assert result.action == 'rebuilt' and result.kept_as.name == 'oe_0.mcap.broken'
    assert _mcap(cut).read_bytes() == data
    assert (cut / 'metadata.yaml').read_bytes() == (complete_log / 'metadata.yaml').read_bytes()
    assert _digest(cut / 'oe_0.mcap.broken') == before
    assert _files(cut) == ['metadata.yaml', 'oe_0.mcap', 'oe_0.mcap.broken']


def test_a_truncated_log_keeps_every_message_of_its_whole_chunks(complete_log, tmp_path):
    data = _mcap(complete_log).read_bytes()
    cut = _copy(complete_log, tmp_path / 'cut', len(data) * 3 // 4)
    result = repair(cut)
    kept = _messages(_mcap(cut))
    assert 0 < result.messages == len(kept) < len(_messages(_mcap(complete_log)))
    assert kept == _messages(_mcap(complete_log))[:len(kept)]
    assert BagReader(cut).counts['/refuel/attitude'] > 0


def test_a_second_repair_leaves_a_complete_log_alone(complete_log, tmp_path):
    cut = _copy(complete_log, tmp_path / 'cut', len(_mcap(complete_log).read_bytes()) // 2)
    first = repair(cut)
    digests = {name: _digest(cut / name) for name in _files(cut)}
    second = repair(cut)
    assert second.action == 'complete' and second.messages == first.messages
    assert {name: _digest(cut / name) for name in _files(cut)} == digests


def test_a_cleanly_closed_log_needs_no_repair_and_is_not_touched(complete_log, tmp_path):
    """Issue 25: repair on an intact log said "rebuilt" and renamed it to .broken."""
    log = tmp_path / 'intact'
    shutil.copytree(complete_log, log)  # with its metadata.yaml, as the writer left it
    digests = {name: _digest(log / name) for name in _files(log)}
    result = repair(log)
    assert result.action == 'complete' and result.kept_as is None
    assert 'nothing to repair' in describe(result, log)
    assert {name: _digest(log / name) for name in _files(log)} == digests  # no .broken


def _repair_cli(log, fsize=None):
    def limit():
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))
    return subprocess.run([sys.executable, '-m', 'refuel_ros', 'log', 'repair', str(log)],
                          capture_output=True, text=True, timeout=300, preexec_fn=limit)


@pytest.mark.process
def test_a_repair_that_runs_out_of_room_changes_nothing_and_the_next_one_works(
        complete_log, tmp_path):
    """The issue's first reproduction, with RLIMIT_FSIZE standing in for the full disk:
    the repair fails in one line, every file is as it was, nothing is left behind; the next
    repair, with room, keeps every message."""
    data = _mcap(complete_log).read_bytes()
    cut = _copy(complete_log, tmp_path / 'cut', len(data) - 4000)
    before = {name: _digest(cut / name) for name in _files(cut)}
    failed = _repair_cli(cut, fsize=len(data) // 3)
    assert failed.returncode == 2, failed.stderr
    assert failed.stderr.count('\n') == 1 and 'File too large' in failed.stderr
    assert 'Traceback' not in failed.stderr
    assert {name: _digest(cut / name) for name in _files(cut)} == before
    done = _repair_cli(cut)
    assert done.returncode == 0, done.stderr
    assert 'rebuilt with' in done.stdout
    kept = _messages(_mcap(cut))
    assert len(kept) > 30000 and kept == _messages(_mcap(complete_log))[:len(kept)]
    assert _digest(cut / 'oe_0.mcap.broken') == before['oe_0.mcap']


def test_an_empty_file_beside_the_kept_original_is_not_taken_for_the_log(
        complete_log, tmp_path):
    """The state the old repair left after a full disk: a 0-byte .mcap beside the original
    renamed .broken. The repair rebuilds from the original, which stays as it is."""
    data = _mcap(complete_log).read_bytes()
    log = tmp_path / 'left'
    log.mkdir()
    (log / 'oe_0.mcap.broken').write_bytes(data[:_data_end(data)])
    (log / 'oe_0.mcap').write_bytes(b'')
    (log / 'metadata.yaml').write_bytes(b'')
    result = repair(log)
    assert result.source.name == 'oe_0.mcap.broken' and result.kept_as is None
    assert _mcap(log).read_bytes() == data
    assert (log / 'oe_0.mcap.broken').read_bytes() == data[:_data_end(data)]
    assert _files(log) == ['metadata.yaml', 'oe_0.mcap', 'oe_0.mcap.broken']


def test_a_partial_file_left_by_a_crashed_repair_never_replaces_the_original(
        complete_log, tmp_path):
    """The issue's second reproduction: an earlier repair crashed after writing 540 bytes.
    Both copies are read; the one with the messages wins, and neither is overwritten: the
    partial file keeps its data under a new name."""
    data = _mcap(complete_log).read_bytes()
    log = tmp_path / 'crashed'
    log.mkdir()
    original = data[:len(data) - 1000]
    (log / 'oe_0.mcap.broken').write_bytes(original)
    (log / 'oe_0.mcap').write_bytes(data[:540])
    result = repair(log)
    assert result.source.name == 'oe_0.mcap.broken'
    assert result.kept_as.name == 'oe_0.mcap.broken.1'
    assert (log / 'oe_0.mcap.broken').read_bytes() == original
    assert (log / 'oe_0.mcap.broken.1').read_bytes() == data[:540]
    assert len(_messages(_mcap(log))) == result.messages > 30000


def test_a_damaged_repaired_log_is_repaired_again_under_a_new_kept_name(complete_log, tmp_path):
    cut = _copy(complete_log, tmp_path / 'cut', len(_mcap(complete_log).read_bytes()) // 2)
    repair(cut)
    first_kept = _digest(cut / 'oe_0.mcap.broken')
    repaired = _mcap(cut).read_bytes()
    _mcap(cut).write_bytes(repaired[:len(repaired) - 200])  # the disk lost the tail again
    result = repair(cut)
    assert result.kept_as.name == 'oe_0.mcap.broken.1'
    assert _digest(cut / 'oe_0.mcap.broken') == first_kept
    assert result.source.name == 'oe_0.mcap.broken'  # the copy with the most messages


def test_ctrl_c_during_a_repair_leaves_every_file_as_it_was(complete_log, tmp_path, monkeypatch):
    cut = _copy(complete_log, tmp_path / 'cut', len(_mcap(complete_log).read_bytes()) - 5000)
    before = {name: _digest(cut / name) for name in _files(cut)}
    written = []

    def interrupted(self, *args, **kwargs):
        written.append(1)
        if len(written) == 5000:
            raise KeyboardInterrupt
        return real_write(self, *args, **kwargs)
    real_write = BagWriter.write_channel
    monkeypatch.setattr(BagWriter, 'write_channel', interrupted)
    with pytest.raises(KeyboardInterrupt):
        repair(cut)
    assert {name: _digest(cut / name) for name in _files(cut)} == before


def test_a_temporary_file_left_by_a_killed_repair_is_removed_and_the_log_rebuilt(
        complete_log, tmp_path):
    cut = _copy(complete_log, tmp_path / 'cut', len(_mcap(complete_log).read_bytes()) - 5000)
    (cut / '.oe_0.mcap.repair-12345.tmp').write_bytes(b'\x89MCAP0\r\n half')
    repair(cut)
    assert _files(cut) == ['metadata.yaml', 'oe_0.mcap', 'oe_0.mcap.broken']


def test_a_stale_metadata_yaml_is_written_again(complete_log, tmp_path):
    """A repair whose last step (metadata.yaml) failed leaves the old yaml with the old
    counts: run again, the yaml is written from the file (the helper's finding)."""
    data = _mcap(complete_log).read_bytes()
    cut = _copy(complete_log, tmp_path / 'cut', len(data) // 2)
    (cut / 'metadata.yaml').write_bytes((complete_log / 'metadata.yaml').read_bytes())
    (cut / '.metadata.yaml.tmp').write_text('half')
    repair(cut)
    (cut / 'metadata.yaml').write_bytes((complete_log / 'metadata.yaml').read_bytes())
    result = repair(cut)
    assert result.action == 'metadata'
    import yaml
    info = yaml.safe_load((cut / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == result.messages == len(_messages(_mcap(cut)))
    assert not (cut / '.metadata.yaml.tmp').exists()


def test_a_complete_log_without_metadata_yaml_gets_it_back(complete_log, tmp_path):
    """What a full disk while finalising leaves: the .mcap complete, metadata.yaml empty."""
    log = _copy(complete_log, tmp_path / 'full')
    (log / 'metadata.yaml').write_bytes(b'')
    digest = _digest(_mcap(log))
    result = repair(log)
    assert result.action == 'metadata'
    assert (log / 'metadata.yaml').read_bytes() == (complete_log / 'metadata.yaml').read_bytes()
    assert _digest(_mcap(log)) == digest and _files(log) == ['metadata.yaml', 'oe_0.mcap']


def test_publish_times_sequences_resets_and_foreign_encodings_survive(tmp_path):
    log = tmp_path / 'rec'
    bag = BagWriter(log, {'generator': 'recorder_node'})
    bag.add_topic('/refuel/flow_rate_cmd', 'std_msgs/msg/Float64')
    bag.write('/refuel/flow_rate_cmd', 1_000, bytes(12), sequence=7, publish_ns=900)
    bag.add_metadata('refuel_ros_reset_1', {'before_t_ns': 1_500})
    bag.write('/refuel/flow_rate_cmd', 2_000, bytes(12), sequence=8, publish_ns=1_900)
    foreign = bag.copy_channel(Channel(id=9, topic='/foreign', message_encoding='json',
                                       metadata={'x': 'y'}, schema_id=7),
                               Schema(id=7, data=b'{}', encoding='jsonschema', name='foreign'))
    bag.write_channel(foreign, 2_500, b'{"a": 1}')
    _killed(bag)  # no summary
    result = repair(log)
    assert result.messages == 3
    with open(_mcap(log), 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        names = [m.name for m in reader.iter_metadata()]
        got = [(c.topic, c.message_encoding, s.encoding if s else None, m.log_time,
                m.publish_time, m.sequence) for s, c, m in reader.iter_messages()]
    assert got == [('/refuel/flow_rate_cmd', 'cdr', 'ros2msg', 1_000, 900, 7),
                   ('/refuel/flow_rate_cmd', 'cdr', 'ros2msg', 2_000, 1_900, 8),
                   ('/foreign', 'json', 'jsonschema', 2_500, 2_500, 0)]
    assert 'refuel_ros_reset_1' in names
    foreign = [c for c in summary.channels.values() if c.topic == '/foreign'][0]
    assert dict(foreign.metadata) == {'x': 'y'}


def test_a_channel_without_a_schema_is_copied_without_one(tmp_path):
    log = tmp_path / 'noschema'
    bag = BagWriter(log, {})
    raw = Channel(id=3, topic='/raw', message_encoding='cdr', metadata={}, schema_id=0)
    bag.write_channel(bag.copy_channel(raw, None), 5, b'abcd')
    _killed(bag)
    assert repair(log).messages == 1
    with open(_mcap(log), 'rb') as f:
        assert [c.schema_id for c in make_reader(f).get_summary().channels.values()] == [0]


def test_nothing_readable_is_one_line_and_changes_nothing(tmp_path):
    log = tmp_path / 'junk'
    log.mkdir()
    (log / 'junk_0.mcap').write_bytes(os.urandom(4096))
    with pytest.raises(RefuelError, match='nothing readable to recover.*nothing was changed'):
        repair(log)
    assert _files(log) == ['junk_0.mcap']


def test_a_directory_without_a_log_is_refused(tmp_path):
    with pytest.raises(RefuelError, match='no .mcap file to repair'):
        repair(tmp_path)
    with pytest.raises(RefuelError, match='not a log directory'):
        repair(tmp_path / 'missing')


def _bomb(path, size, declared=None):
    """A log whose second chunk inflates to `size` bytes of zeros and declares `declared`
    (by default the truth): 3 GiB of zeros compress to about 100 KB."""
    import zstandard
    bag = BagWriter(path, {})
    bag.add_topic('/refuel/flow_rate_cmd', 'std_msgs/msg/Float64')
    bag.write('/refuel/flow_rate_cmd', 1, bytes(12))
    bag.flush()
    compressor = zstandard.ZstdCompressor()
    chunk_body = compressor.compressobj()
    data = b''.join(chunk_body.compress(bytes(1 << 20)) for _ in range(size >> 20))
    data += chunk_body.flush()
    from mcap.data_stream import RecordBuilder
    builder = RecordBuilder()
    Chunk(compression='zstd', data=data, message_start_time=0, message_end_time=0,
          uncompressed_crc=0, uncompressed_size=declared or size).write(builder)
    bag._file.write(builder.end())
    bag.abandon()
    return len(data)


def test_a_decompression_bomb_is_refused_at_its_declared_size(tmp_path):
    """A chunk that declares 3 GiB: reading stops there with a reason, before any of it is
    inflated; the repair keeps the message before it."""
    _bomb(tmp_path / 'bomb', 1 << 20, declared=3 << 30)
    with open(_mcap(tmp_path / 'bomb'), 'rb') as f:
        with pytest.raises(DamagedLog, match='declares 3221225472 bytes uncompressed'):
            list(records(f))
    # a bound of this reader is not damage: the file may be whole, so it is never replaced
    before = _digest(_mcap(tmp_path / 'bomb'))
    with pytest.raises(RefuelError, match='cannot be read past 1 messages.*nothing was changed'):
        repair(tmp_path / 'bomb')
    assert _files(tmp_path / 'bomb') == ['bomb_0.mcap']
    assert _digest(_mcap(tmp_path / 'bomb')) == before


# The child's own peak RSS in kB: VmHWM of its address space. ru_maxrss is not it: Linux
# keeps it across fork and exec, so a child of a pytest worker of 250 MB reported 251 MB.
_PEAK_RSS = ("print(next(line.split()[1] for line in open('/proc/self/status')"
             " if line.startswith('VmHWM')))\n")


@pytest.mark.process
def test_a_chunk_that_inflates_past_its_declared_size_is_cut_there(tmp_path):
    """The chunk says 1 MiB and holds 300 MiB: the decompressor's output is capped, so memory
    stays near the declared size (measured in a child process: its peak RSS)."""
    _bomb(tmp_path / 'liar', 300 << 20, declared=1 << 20)
    code = ('from refuel_ros.log import stream\n'
            f'f = open({str(_mcap(tmp_path / "liar"))!r}, "rb")\n'
            'try:\n'
            '    list(stream.records(f))\n'
            'except stream.DamagedLog as exc:\n'
            '    print(exc)\n'
            + _PEAK_RSS)
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=300, check=True).stdout.splitlines()
    assert 'not the 1048576 it declares' in out[0]
    assert int(out[1]) < 250_000  # kB: the 300 MiB were never held


@pytest.mark.process
def test_billion_laughs_in_the_qos_metadata_is_copied_not_expanded(tmp_path):
    laughs = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + ''.join(
        f'{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},'
        f'*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},'
        f'*{chr(97 + i)}]\n' for i in range(9))
    log = tmp_path / 'laughs'
    bag = BagWriter(log, {})
    channel = bag.copy_channel(Channel(id=1, topic='/x', message_encoding='cdr',
                                       metadata={'offered_qos_profiles': laughs}, schema_id=1),
                               Schema(id=1, data=b'float64 data\n', encoding='ros2msg',
                                      name='std_msgs/msg/Float64'))
    bag.write_channel(channel, 1, bytes(12))
    _killed(bag)
    code = ('from refuel_ros.log.repair import repair\n'
            f'print(repair({str(log)!r}).messages)\n'
            + _PEAK_RSS)
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=300, check=True).stdout.split()
    assert out[0] == '1' and int(out[1]) < 250_000
    with open(_mcap(log), 'rb') as f:
        channel = list(make_reader(f).get_summary().channels.values())[0]
    assert channel.metadata['offered_qos_profiles'] == laughs


def test_a_full_disk_while_writing_metadata_yaml_names_that_file(tmp_path, monkeypatch):
    """The .mcap is complete; only metadata.yaml failed: the error says which, and leaves no
    empty metadata.yaml behind."""
    bag = BagWriter(tmp_path / 'log', {})
    bag.add_topic('/refuel/flow_rate_cmd', 'std_msgs/msg/Float64')
    bag.write('/refuel/flow_rate_cmd', 1, bytes(12))
    real_open = open

    def full(path, mode='r', *args, **kwargs):
        if str(path).endswith('.metadata.yaml.tmp'):
            raise OSError(28, 'No space left on device')
        return real_open(path, mode, *args, **kwargs)
    monkeypatch.setattr('builtins.open', full)
    with pytest.raises(LogWriteError) as failure:
        bag.close()
    monkeypatch.undo()
    message = str(failure.value)
    assert message.startswith(f'{tmp_path / "log" / "metadata.yaml"}: writing failed: No space')
    assert 'log_0.mcap is complete' in message and 'refuel log repair' in message
    assert _files(tmp_path / 'log') == ['log_0.mcap']
    assert repair(tmp_path / 'log').action == 'metadata'
    assert BagReader(tmp_path / 'log').counts == {'/refuel/flow_rate_cmd': 1}


def _tmpfs(path, size):
    path.mkdir()
    if os.geteuid() != 0 or shutil.which('mount') is None:
        return False
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', f'size={size}', 'tmpfs', str(path)],
                          capture_output=True)
    return done.returncode == 0


@pytest.mark.process
def test_a_real_full_disk_during_repair_then_room_again(complete_log, tmp_path):
    """The issue's reproduction on a real file system: a small tmpfs, filled up."""
    disk = tmp_path / 'disk'
    if not _tmpfs(disk, '8m'):
        pytest.skip('mounting a tmpfs needs root')
    try:
        data = _mcap(complete_log).read_bytes()
        log = _copy(complete_log, disk / 'oe', len(data) - 3000)
        before = _digest(_mcap(log))
        filler = disk / 'filler'
        with open(filler, 'wb') as f:
            try:
                while True:
                    f.write(bytes(64 << 10))
                    f.flush()
            except OSError:
                pass
        with pytest.raises(LogWriteError, match='No space left on device'):
            repair(log)
        assert _files(log) == ['oe_0.mcap'] and _digest(_mcap(log)) == before
        filler.unlink()
        result = repair(log)
        assert result.messages > 30000 and _digest(log / 'oe_0.mcap.broken') == before
    finally:
        subprocess.run(['umount', str(disk)], check=False)


def test_the_stream_reader_checks_chunk_crcs(complete_log, tmp_path):
    data = bytearray(_mcap(complete_log).read_bytes())
    with open(_mcap(complete_log), 'rb') as f:
        first = make_reader(f).get_summary().chunk_indexes[0]
    offset = first.chunk_start_offset + 9 + 8 + 8 + 8  # opcode, length, times, size: CRC
    crc = struct.unpack_from('<I', data, offset)[0]
    struct.pack_into('<I', data, offset, crc ^ 1)
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    with open(bad, 'rb') as f:
        with pytest.raises(DamagedLog, match='CRC'):
            list(records(f))


def test_a_file_name_with_glob_characters_is_rebuilt_from_its_kept_copy(complete_log, tmp_path):
    """'[' and '*' are a file name's, not a pattern's: the second repair finds the kept copy
    (before, it saw none and refused with 'nothing readable')."""
    data = _mcap(complete_log).read_bytes()
    log = tmp_path / 'odd'
    log.mkdir()
    name = 'run[1]*_0.mcap'
    (log / name).write_bytes(data[:len(data) * 2 // 3])
    first = repair(log)
    (log / name).write_bytes(data[:len(data) // 3])  # the rebuilt file damaged in turn
    second = repair(log)
    assert second.source.name == f'{name}.broken' and second.messages == first.messages
    assert _files(log) == ['metadata.yaml', name, f'{name}.broken', f'{name}.broken.1']


def test_a_fifo_for_metadata_yaml_does_not_block_the_repair(complete_log, tmp_path):
    log = _copy(complete_log, tmp_path / 'fifo')
    os.mkfifo(log / 'metadata.yaml')
    assert repair(log).action == 'metadata'  # a FIFO is no metadata.yaml: written again
    assert (log / 'metadata.yaml').is_file()


def test_a_failed_swap_is_one_line_and_every_copy_stays(complete_log, tmp_path, monkeypatch):
    """os.replace refused (a read-only file system, EXDEV): one RefuelError, the damaged
    file under its name, no temporary left."""
    data = _mcap(complete_log).read_bytes()
    log = _copy(complete_log, tmp_path / 'ro', len(data) // 2)
    before = _digest(_mcap(log))

    def refuse(*args):
        raise OSError(30, 'Read-only file system', str(args[1]))
    monkeypatch.setattr(os, 'replace', refuse)
    with pytest.raises(RefuelError, match='Read-only file system; the repair stopped and every '
                       'copy of the log is still there'):
        repair(log)
    assert _digest(log / 'oe_0.mcap') == before
    assert not [n for n in _files(log) if n.endswith('.tmp')]


def test_odd_kept_names_and_foreign_custom_data_are_no_traceback(complete_log, tmp_path):
    data = _mcap(complete_log).read_bytes()
    log = _copy(complete_log, tmp_path / 'odd', len(data) // 2)
    (log / 'oe_0.mcap.broken.²').write_bytes(b'not a kept copy of ours')  # '²'.isdigit()
    assert repair(log).action == 'rebuilt'
    assert (log / 'oe_0.mcap.broken.²').read_bytes() == b'not a kept copy of ours'
    foreign = tmp_path / 'foreign'
    foreign.mkdir()
    from mcap.writer import Writer
    from refuel_ros.log.bag import ROSBAG2_RECORD
    with open(foreign / 'f_0.mcap', 'wb') as f:
        w = Writer(f)
        w.start('ros2', 'elsewhere')
        channel = w.register_channel('/x', 'cdr', 0)
        w.add_message(channel, 1, b'\x00\x01\x00\x00', 1)
        w.add_metadata(ROSBAG2_RECORD,
                       {'serialized_metadata': 'version: 9\ncustom_data: [1, 2]\n'})
        w.finish()
    assert repair(foreign).action == 'metadata'  # a list where a mapping belongs: dropped
    import yaml
    info = yaml.safe_load((foreign / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['custom_data'] == {}


def test_a_chunk_of_tiny_messages_is_read_in_about_its_own_size(tmp_path):
    """Issue 22: the bounded reader built a list of a chunk's messages, about nine times the
    chunk for 16-byte ones (so 2 GB for one of 256 MiB). Now the chunk is walked, then its
    messages made one at a time: the peak Python allocation (tracemalloc) while reading a
    6 MiB chunk of 200 000 one-byte messages is 3.8 times the chunk (the decompressor's
    buffer and its bytes, twice the chunk, at the peak), where the list took 6.5 times."""
    import tracemalloc
    bag = BagWriter(tmp_path / 'tiny', {}, chunk_size=8 << 20)
    bag.add_topic('/refuel/flow_rate_cmd', 'std_msgs/msg/Float64')
    for k in range(200_000):
        bag.write('/refuel/flow_rate_cmd', k, b'\x00')
    bag.close()
    path = _mcap(tmp_path / 'tiny')
    with open(path, 'rb') as f:
        chunks = [c for c in make_reader(f).get_summary().chunk_indexes]
    biggest = max(c.uncompressed_size for c in chunks)
    assert biggest > 6 << 20  # one chunk: 32 bytes a record
    tracemalloc.start()
    with open(path, 'rb') as f:
        count = sum(1 for record in records(f) if type(record).__name__ == 'Message')
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert count == 200_000
    assert peak < 4.5 * biggest, (peak, biggest)


def test_two_channels_of_one_topic_and_the_attachments_are_copied(tmp_path):
    """A foreign writer may put two channels (two encodings) on one topic and attach files:
    the repair keeps both channels apart and every attachment, byte for byte."""
    from mcap.records import Attachment
    log = tmp_path / 'two'
    bag = BagWriter(log, {})
    schema = Schema(id=1, data=b'float64 data\n', encoding='ros2msg', name='std_msgs/msg/Float64')
    cdr = bag.copy_channel(Channel(id=4, topic='/x', message_encoding='cdr', metadata={},
                                   schema_id=1), schema)
    json = bag.copy_channel(Channel(id=5, topic='/x', message_encoding='json', metadata={},
                                    schema_id=0), None)
    blob = os.urandom(3000)
    bag.add_attachment(Attachment(create_time=7, log_time=8, name='calib.bin',
                                  media_type='application/octet-stream', data=blob))
    for k in range(4):
        bag.write_channel(cdr if k % 2 else json, 10 + k, bytes([k]) * 12)
    _killed(bag)
    assert repair(log).messages == 4
    with open(_mcap(log), 'rb') as f:
        reader = make_reader(f)
        got = [(c.message_encoding, m.log_time, m.data[0]) for _, c, m in reader.iter_messages()]
        attachments = [(a.name, a.media_type, a.log_time, a.create_time, a.data)
                       for a in reader.iter_attachments()]
        channels = reader.get_summary().channels
    assert got == [('json', 10, 0), ('cdr', 11, 1), ('json', 12, 2), ('cdr', 13, 3)]
    assert sorted((c.topic, c.message_encoding) for c in channels.values()) == [
        ('/x', 'cdr'), ('/x', 'json')]
    assert attachments == [('calib.bin', 'application/octet-stream', 8, 7, blob)]
    info = load_yaml((log / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert [(t['topic_metadata']['serialization_format'], t['message_count'])
            for t in info['topics_with_message_count']] == [('cdr', 2), ('json', 2)]


_HOLD = ('import sys\nfrom refuel_ros.log.bag import BagWriter\n'
         'bag = BagWriter(sys.argv[1], {})\n'
         "bag.add_topic('/refuel/flow_rate_cmd', 'std_msgs/msg/Float64')\n"
         "bag.write('/refuel/flow_rate_cmd', 1, bytes(12))\nbag.flush()\n"
         "print('writing', flush=True)\nsys.stdin.readline()\n")


@pytest.mark.process
def test_a_log_still_being_written_is_not_repaired(tmp_path):
    """A recorder holds its directory's lock while it writes: a repair then (or a second
    repair) changes nothing and says why; once the writer is gone, the repair runs."""
    log = tmp_path / 'live'
    writer = subprocess.Popen([sys.executable, '-c', _HOLD, str(log)], stdin=subprocess.PIPE,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert writer.stdout.readline() == 'writing\n'  # its lock is held from here
        before = {name: _digest(log / name) for name in _files(log)}
        with pytest.raises(RefuelError, match='another process is writing this log.*nothing '
                                              'was changed'):
            repair(log)
        assert {name: _digest(log / name) for name in _files(log)} == before
    finally:
        writer.kill()  # as a crash: no summary, and the kernel drops the lock
        writer.wait(timeout=60)
    assert repair(log).messages == 1


def test_a_directory_named_like_the_mcap_file_is_refused(tmp_path):
    log = tmp_path / 'odd'
    (log / 'odd_0.mcap').mkdir(parents=True)
    with pytest.raises(RefuelError, match='a directory, not an MCAP file; nothing was changed'):
        repair(log)
    assert (log / 'odd_0.mcap').is_dir()
