"""recorder_node as users run it (processes, real DDS): started before sim_node (which holds
step 0 until it matched: wait_for_subscribers:=1) it has the run from step 0, equal byte for
byte to sim_node's own recording; started later it has every step
from its start with no gap; killed, it loses at most about flush_period_s."""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from refuel_ros.log import BagReader
from processes import LineReader
from refuel_ros.log.repair import repair
from rosbag2_port import read_metadata

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros
BIN = os.path.dirname(sys.executable)


class Process:
    """A console script in its own process, its output read line by line."""

    def __init__(self, domain, exe, *ros_args):
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED='1')
        self.proc = subprocess.Popen([os.path.join(BIN, exe), '--ros-args', *ros_args],
                                     env=env, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True,
                                     stdin=subprocess.DEVNULL)
        self.reader = LineReader(self.proc)
        self.lines = self.reader.lines

    def wait_for(self, text, timeout=60.0):
        return self.reader.wait_for(text, timeout)

    def stop(self, sig=signal.SIGINT, timeout=60.0):
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        self.proc.wait(timeout=timeout)
        self.lines.append(self.reader.rest())
        return self.proc.returncode


def _wait_for_count(recorder, count, timeout=120.0):
    """Until the recorder's status line says it has recorded count messages."""
    deadline = time.monotonic() + timeout
    while True:
        line = recorder.wait_for('messages,', timeout=max(1.0, deadline - time.monotonic()))
        if int(line.splitlines()[-1].split(']: ')[-1].split()[0]) >= count:
            return


def _state_topics(truth):
    return [t for t in truth.topics if t.startswith('/refuel/') or t == '/clock'
            if truth.counts[t] and t not in ('/refuel/control_torque', '/refuel/flow_rate_cmd')]


def _published(bag, topic):
    """A topic's CDR bytes in publishing order (the publisher's source timestamps): log time
    is reception, and DDS may deliver a retransmitted sample after a later one."""
    return [d for _, _, _, d in sorted(bag.records([topic]), key=lambda r: r[2])]


def _stamps(bag, topic):
    from refuel_ros.log import types
    out = []
    for _, _, data in bag.raw_messages([topic]):
        msg = types.deserialize(data, bag.topics[topic])
        stamp = msg.clock if topic == '/clock' else msg.header.stamp
        out.append(stamp.sec * 1_000_000_000 + stamp.nanosec)
    return np.array(out)


def test_recorder_started_first_has_every_step_from_step_0(ros_domain, tmp_path):
    truth, live = tmp_path / 'truth', tmp_path / 'live'
    recorder = Process(ros_domain, 'recorder_node', '-p', f'output:={live}',
                       '-p', 'status_period_s:=0.0')
    try:
        recorder.wait_for('recording to')
        # markers at every step (100 Hz): the run ends with the last ones in flight, which the
        # exit's wait for acknowledgements must cover (it left the markers out: 37 were lost)
        sim = Process(ros_domain, 'sim_node', '-p', 'duration_s:=4', '-p', f'record:={truth}',
                      '-p', 'status_period_s:=0.0', '-p', 'name_check_s:=0',
                      '-p', 'wait_for_subscribers:=1',
                      '-p', 'markers_hz:=100.0')
        out, _ = sim.proc.communicate(timeout=120)  # ends at duration_s, once acked
        assert sim.proc.returncode == 0, out
    finally:
        assert recorder.stop() == 0, ''.join(recorder.lines)
    truth_bag, live_bag = BagReader(truth), BagReader(live)
    topics = _state_topics(truth_bag)
    assert len(topics) >= 12 and truth_bag.counts['/refuel/attitude'] == 401
    for topic in topics:
        expected = [d for _, _, d in truth_bag.raw_messages([topic])]
        recorded = _published(live_bag, topic)
        assert len(recorded) == len(expected), topic
        assert recorded == expected, topic  # the very bytes sim_node published
    assert min(_stamps(live_bag, '/refuel/attitude')) == 0  # step 0
    assert truth_bag.counts['/diagnostics'] >= 4  # the node's record has every output
    assert truth_bag.counts['/refuel/markers'] >= 300  # nearly every step's
    for log in (truth, live):  # both read in rosbag2 (its read_metadata, ported)
        assert read_metadata(next(log.glob('*.mcap')))['version'] == 9


def test_recorder_started_later_has_no_gap_from_its_start(ros_domain, tmp_path):
    truth, live = tmp_path / 'truth', tmp_path / 'live'
    sim = Process(ros_domain, 'sim_node', '-p', f'record:={truth}', '-p', 'state_depth:=20',
                  '-p', 'status_period_s:=0.5', '-p', 'name_check_s:=0')
    try:
        sim.wait_for('moved')  # stepping for a while: history (20 steps) < what ran
        sim.wait_for('moved')
        recorder = Process(ros_domain, 'recorder_node', '-p', f'output:={live}',
                           '-p', 'status_period_s:=0.5')
        try:
            _wait_for_count(recorder, 3000)  # by its own status lines: 200+ steps
        finally:
            assert recorder.stop() == 0, ''.join(recorder.lines)
    finally:
        assert sim.stop() == 0, ''.join(sim.lines)
    truth_bag, live_bag = BagReader(truth), BagReader(live)
    stamps = np.sort(_stamps(live_bag, '/refuel/attitude'))
    assert stamps[0] > 0  # it came late: from its start, not from step 0
    assert set(np.diff(stamps)) == {10_000_000}  # every 10 ms step, no gap
    for topic in _state_topics(truth_bag):
        expected = [d for _, _, d in truth_bag.raw_messages([topic])]
        recorded = _published(live_bag, topic)
        assert len(recorded) > (10 if topic == '/refuel/markers' else 100), topic
        start = expected.index(recorded[0])
        assert expected[start:start + len(recorded)] == recorded, topic  # contiguous
    for _, log_ns, publish_ns, _ in live_bag.records():
        assert log_ns >= publish_ns  # each message's own reception, not a burst's
    from refuel_ros.analysis.arrays import load_log
    arrays, truth_arrays = load_log(live), load_log(truth)
    transfer = arrays['/refuel/transfer']  # no header: put at its step's stamp
    assert set(transfer.t) <= set(arrays['/refuel/mass_properties'].t)
    assert np.allclose(np.diff(transfer.t), 0.01)
    at = {round(t, 6): row for t, row in zip(truth_arrays['/refuel/transfer'].t,
                                             truth_arrays['/refuel/transfer'].fields['data'])}
    for t, row in zip(transfer.t, transfer.fields['data']):
        np.testing.assert_array_equal(row, at[round(t, 6)])  # the right step's values


def test_a_killed_recorder_loses_at_most_about_flush_period(ros_domain, tmp_path):
    live = tmp_path / 'killed'
    flush = 0.5
    sim = Process(ros_domain, 'sim_node', '-p', 'status_period_s:=0.0', '-p', 'name_check_s:=0')
    try:
        recorder = Process(ros_domain, 'recorder_node', '-p', f'output:={live}',
                           '-p', f'flush_period_s:={flush}', '-p', 'status_period_s:=0.5')
        _wait_for_count(recorder, 3000)
        for _ in range(6):
            recorder.wait_for('messages,')  # 3 s more: several flushes
        killed_at = time.time_ns()
        recorder.stop(sig=signal.SIGKILL)
    finally:
        assert sim.stop() == 0, ''.join(sim.lines)
    repair(live)
    bag = BagReader(live)
    last = max(t for _, t, _ in bag.raw_messages(['/refuel/attitude']))  # wall reception
    gap = (killed_at - last) / 1e9
    with open(next(live.glob('*.mcap.broken')), 'rb') as f:
        size = len(f.read())
    assert size > 0
    # a 1 MiB chunk held 8 s at this rate before flush_period_s; now about the period
    print(f'recorder killed: last {gap:.3f} s lost (flush_period_s {flush})')
    assert 0.0 <= gap <= flush + 1.5, gap
