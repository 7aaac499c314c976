"""recorder_node and replay_node over real DDS; repair of a recorder killed with SIGKILL."""
import importlib.util
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from refuel_ros.errors import RefuelError  # noqa: E402
from refuel_ros.log import BagReader  # noqa: E402
from refuel_ros.log.repair import repair  # noqa: E402
from refuel_ros.ros.recorder_node import RecorderNode  # noqa: E402
from refuel_ros.ros.replay_node import ReplayNode  # noqa: E402
from refuel_ros.ros.sim_node import SimNode  # noqa: E402

pytestmark = pytest.mark.ros


def _spin_until(executor, predicate, tick=None, timeout=30.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'condition not reached in time'
        wait = tick() if tick else 0.01
        executor.spin_once(timeout_sec=min(wait, 0.01))


def test_recorder_keeps_every_message_byte_identical(ros_context, tmp_path):
    """sim_node records itself in-process (ground truth); recorder_node records over DDS:
    200 steps later both hold the same messages, in order, none lost, from step 0: the node
    holds step 0 until every state topic has a subscriber (wait_for_subscribers:=1), as its
    topics are volatile (a late subscriber gets the present, not a history)."""
    truth, live = tmp_path / 'truth', tmp_path / 'live'
    executor = SingleThreadedExecutor(context=ros_context)
    recorder = RecorderNode(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(live)), Parameter('discovery_period_s', value=0.05)])
    sim = SimNode(context=ros_context, parameter_overrides=[
        Parameter('real_time_factor', value=1.0), Parameter('record', value=str(truth)),
        Parameter('wait_for_subscribers', value=1)])
    executor.add_node(recorder)
    executor.add_node(sim)
    topics = [p.topic_name for p in sim.pubs.values()]
    _spin_until(executor, lambda: sim.steps >= 200, tick=sim.tick)
    sim.paused = True
    sent = sim.recording.recording.bag._topics  # the node's own count of what it published
    _spin_until(executor, lambda: all(recorder.bag._topics[t]['count'] >= sent[t]['count']
                                      for t in topics))
    sim.close()
    recorder.close()
    executor.shutdown()
    sim.destroy_node()
    recorder.destroy_node()
    truth_bag, live_bag = BagReader(truth), BagReader(live)
    assert _metadata_counts(live) == live_bag.counts
    for topic in topics:  # in publishing order (log time is reception)
        recorded = [d for _, _, _, d in sorted(live_bag.records([topic]), key=lambda r: r[2])]
        expected = [d for _, _, d in truth_bag.raw_messages([topic])]
        assert recorded == expected, topic  # the very bytes, /clock included
        assert len(recorded) == 201
        assert live_bag.topics[topic] == truth_bag.topics[topic]


def _metadata_counts(path):
    import yaml
    meta = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return {t['topic_metadata']['name']: t['message_count']
            for t in meta['topics_with_message_count']}


def test_replay_into_recorder_reproduces_messages_and_timing(ros_context, tmp_path):
    from refuel_ros.cli import main as cli
    source, copy = tmp_path / 'source', tmp_path / 'copy'
    assert cli(['simulate', 'oe_astro_nextsat', '--duration', '20', '--rate', '5',
                '--out', str(source)]) == 0
    executor = SingleThreadedExecutor(context=ros_context)
    recorder = RecorderNode(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(copy)), Parameter('discovery_period_s', value=0.05)])
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('log', value=str(source)), Parameter('rate', value=10.0)])
    executor.add_node(recorder)
    executor.add_node(replay)
    _spin_until(executor, lambda: set(replay.pubs) <= set(recorder.subscribed) and all(
        p.get_subscription_count() > 0 for p in replay.pubs.values()))
    _spin_until(executor, lambda: replay.done, tick=replay.tick)
    for _ in range(200):
        executor.spin_once(timeout_sec=0.005)
    recorder.close()
    executor.shutdown()
    lateness = np.array(replay.lateness)
    replay.destroy_node()
    recorder.destroy_node()
    original, again = BagReader(source), BagReader(copy)
    for topic, msgtype in original.topics.items():
        a = [d for _, _, d in original.raw_messages([topic])]
        b = [d for _, _, d in again.raw_messages([topic])]
        if topic == '/diagnostics':  # the recorder's own status is on it too
            b = [d for d in b if b'refuel simulate' in d]
        if importlib.util.find_spec(msgtype.split('/')[0]) is None:
            assert b == [], topic  # /tf where tf2_msgs is not installed: not replayed
            continue
        assert a == b, topic
    assert again.counts['/clock'] == original.counts['/clock']
    # Timing, from the replay's own record and the publish times DDS stamped (not from when
    # this busy machine let the recorder take them): no message goes before its time, the
    # original spacing / 10 (a 5 Hz log: 20 ms) is kept, and each lateness is what the node
    # reports for it.
    published = np.array(sorted(p for _, _, p, _ in again.records(['/refuel/attitude'])))
    due = np.array([t for _, t, _ in original.raw_messages(['/refuel/attitude'])]) * 1e-9 / 10.0
    assert (lateness >= 0.0).all()
    offsets = (published - published[0]) * 1e-9 - (due - due[0])
    assert offsets.min() > -lateness.max() - 1e-3  # never early (clocks: realtime, monotonic)
    assert abs(np.median(np.diff(published)) * 1e-9 - 0.02) < 0.005


def test_sigkilled_recorder_log_is_repaired(ros_domain, tmp_path):
    """A recorder killed mid-run keeps every message of the chunks it had flushed."""
    log = tmp_path / 'killed'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    bin_dir = os.path.dirname(sys.executable)
    sim = subprocess.Popen([os.path.join(bin_dir, 'sim_node'), '--ros-args', '-p',
                            'real_time_factor:=0.0', '-p', 'status_period_s:=0.0'], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rec = subprocess.Popen([os.path.join(bin_dir, 'recorder_node'), '--ros-args', '-p',
                            f'output:={log}', '-p', 'status_period_s:=0.2'], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        mcap = log / 'killed_0.mcap'
        deadline = time.monotonic() + 60
        while not (mcap.exists() and mcap.stat().st_size > 3_000_000):
            assert time.monotonic() < deadline, 'recorder wrote too little'
            time.sleep(0.2)  # polling a file size, not synchronising with DDS
        rec.send_signal(signal.SIGKILL)
        rec.wait(timeout=30)
    finally:
        sim.send_signal(signal.SIGINT)
        sim.wait(timeout=30)
    with pytest.raises(RefuelError, match='not a complete MCAP file'):
        BagReader(log)
    kept = repair(log).messages
    bag = BagReader(log)
    assert kept == sum(bag.counts.values()) > 1000
    assert (log / 'killed_0.mcap.broken').is_file()
    from rosbags.highlevel import AnyReader
    with AnyReader([log]) as reader:
        assert sum(1 for _ in reader.messages()) == kept


def test_replay_topic_filter_and_remap(ros_context, tmp_path):
    from geometry_msgs.msg import Vector3Stamped

    from refuel_ros.cli import main as cli
    source = tmp_path / 'source'
    assert cli(['simulate', 'oe_astro_nextsat', '--duration', '4', '--rate', '5',
                '--out', str(source)]) == 0
    replay = ReplayNode(context=ros_context, parameter_overrides=[
        Parameter('log', value=str(source)), Parameter('rate', value=20.0),
        Parameter('topics', value=['/refuel/angular_velocity']),
        Parameter('remap', value=['/refuel/angular_velocity:=/other/rate'])])
    probe = rclpy.node.Node('probe', context=ros_context)
    got = []
    probe.create_subscription(Vector3Stamped, '/other/rate', got.append, 100)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(replay)
    executor.add_node(probe)
    assert set(replay.pubs) == {'/refuel/angular_velocity'}  # the log has /clock: not asked
    _spin_until(executor, lambda: replay.pubs['/refuel/angular_velocity']
                .get_subscription_count() > 0)
    _spin_until(executor, lambda: replay.done and len(got) == 21, tick=replay.tick)
    expected = [m.vector.y for _, _, m in BagReader(source).messages(
        ['/refuel/angular_velocity'])]
    assert [m.vector.y for m in got] == expected
    executor.shutdown()
    probe.destroy_node()
    replay.destroy_node()


def test_recorder_keeps_the_offered_qos_and_source_timestamps(ros_context, tmp_path):
    """Deadline, lifespan, reliability, durability as discovery reports them (history and
    depth are not in DDS discovery data: they read unknown / 0, as in rosbag2's logs);
    publish time is the publisher's source timestamp, log time the reception."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from mcap.reader import make_reader
    out = tmp_path / 'qos'
    probe = rclpy.node.Node('probe', context=ros_context)
    offered = QoSProfile(depth=7, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL,
                         deadline=Duration(seconds=2, nanoseconds=500_000_000),
                         lifespan=Duration(seconds=7))
    pub = probe.create_publisher(Vector3Stamped, '/refuel/probe', offered)
    recorder = RecorderNode(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(out)), Parameter('discovery_period_s', value=0.05)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    executor.add_node(probe)
    _spin_until(executor, lambda: '/refuel/probe' in recorder.subscribed
                and pub.get_subscription_count() > 0)
    before = time.time_ns()
    for _ in range(5):
        pub.publish(Vector3Stamped())
    _spin_until(executor, lambda: recorder.count >= 5)
    recorder.close()
    executor.shutdown()
    recorder.destroy_node()
    probe.destroy_node()
    qos = BagReader(out).offered_qos['/refuel/probe']
    assert len(qos) == 1
    assert qos[0]['reliability'] == 'reliable' and qos[0]['durability'] == 'transient_local'
    assert qos[0]['deadline'] == {'sec': 2, 'nsec': 500_000_000}
    assert qos[0]['lifespan'] == {'sec': 7, 'nsec': 0}
    assert (qos[0]['history'], qos[0]['depth']) == ('unknown', 0)
    with open(next(out.glob('*.mcap')), 'rb') as f:
        messages = [m for _, _, m in make_reader(f).iter_messages()]
    assert len(messages) == 5
    for m in messages:
        assert before <= m.publish_time <= m.log_time  # sent, then received


def test_losses_before_a_topics_first_message_are_history_not_losses(ros_context, tmp_path):
    """The rule itself (whether DDS reports the history a late reader missed, and when, is
    the middleware's timing): a lost event before a topic's first message is counted apart,
    one after it is a loss."""
    from types import SimpleNamespace
    recorder = RecorderNode(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'rule'))])
    try:
        name = '/refuel/attitude'
        recorder.lost[name] = recorder.before_start[name] = recorder.taken[name] = 0
        recorder._on_lost(name, SimpleNamespace(total_count_change=60))
        assert (recorder.before_start[name], recorder.lost[name]) == (60, 0)
        recorder.taken[name] = 1  # a message recorded
        recorder._on_lost(name, SimpleNamespace(total_count_change=3))
        assert (recorder.before_start[name], recorder.lost[name]) == (60, 3)
    finally:
        recorder.close()
        recorder.destroy_node()


class _Counted:
    """A file that counts the bytes read from it."""

    def __init__(self, f, tally):
        self._f, self._tally = f, tally

    def read(self, n=-1):
        data = self._f.read(n)
        self._tally[0] += len(data)
        return data

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()


def test_replay_starts_without_reading_the_whole_log(ros_context, tmp_path, monkeypatch):
    """Issue 25: replay_node read every message before the first (68 s on a 906 k-message
    log). Its start-up work, bytes read until the first message is out, must not grow with
    the log: measured on two logs 20x apart, by the bytes read, not by a clock."""
    from refuel_ros.log import bag as bag_module
    from refuel_ros.cli import main as cli
    tally = [0]
    real_open = bag_module.BagReader._open
    monkeypatch.setattr(bag_module.BagReader, '_open',
                        lambda self: _Counted(real_open(self), tally))
    read = {}
    for name, duration in (('short', '200'), ('long', '4000')):
        assert cli(['simulate', 'oe_astro_nextsat', '--duration', duration, '--rate', '1',
                    '--out', str(tmp_path / name)]) == 0
        tally[0] = 0
        replay = ReplayNode(context=ros_context, parameter_overrides=[
            Parameter('log', value=str(tmp_path / name)), Parameter('rate', value=1e6)])
        replay.tick()
        assert replay.published >= 1
        read[name] = tally[0]
        size = next((tmp_path / name).glob('*.mcap')).stat().st_size
        replay.destroy_node()
    assert read['long'] < 0.25 * size  # not the file: its index and its first chunk
    assert read['long'] < 3 * read['short']
