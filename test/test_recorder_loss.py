"""recorder_node at sim_node's flat-out rate on a loaded machine (a CPU hog runs beside it).

Losses are counted twice, independently: from the log, against the stamps a free-running
sim_node publishes (every step once, k * 10 ms), and by the recorder, from the gaps in each
publisher's sequence numbers (ros/sequence.py; the middleware's message-lost events, which
rosbag2's recorder counts, missed 20 % of them on a loaded machine). The two must agree
topic by topic.

* Loaded: with sim_node's default state history (depth 1000) the reliable state topics lose
  nothing; /clock, best effort with depth 1 by ROS convention, loses only what is counted.
* Loaded and starved: the recorder is also frozen (SIGSTOP) for 100 ms every 0.3 s, and the
  state history is cut to 10: messages are lost, and every one of them is counted."""
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip('rclpy')

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402

from refuel_ros.log import BagReader  # noqa: E402
from refuel_ros.scenario import load_scenario  # noqa: E402

pytestmark = pytest.mark.ros
BIN = Path(sys.executable).parent
STEP_NS = 10_000_000  # sim_node's default 100 Hz
STEPS = 8000
HOG = 'import time\nend = time.monotonic() + 300\nwhile time.monotonic() < end: pass\n'


def _stamps(bag, topic):
    out = []
    for _, _, msg in bag.messages([topic]):
        t = msg.clock if hasattr(msg, 'clock') else msg.header.stamp
        out.append(t.sec * 1_000_000_000 + t.nanosec)
    return out


def _freeze_now_and_then(proc, stop, freeze_s):
    while freeze_s and not stop.is_set():
        stop.wait(0.3)
        if proc.poll() is not None:
            return
        proc.send_signal(signal.SIGSTOP)
        stop.wait(freeze_s)
        proc.send_signal(signal.SIGCONT)


def _settled(seen):
    """Two reports running with no loss and nothing recorded but the recorder's own report
    (it records /diagnostics, its own included): it has taken everything sent to it."""
    if len(seen) < 2:
        return False
    a, b = seen[-2], seen[-1]
    return a['messages_lost'] == b['messages_lost'] and \
        int(b['messages_recorded']) - int(a['messages_recorded']) <= 1


def _wait_settled(executor, seen):
    deadline = time.monotonic() + 120.0
    while not _settled(seen):
        assert time.monotonic() < deadline, f'recorder never settled: {seen[-2:]}'
        executor.spin_once(timeout_sec=0.1)


@pytest.mark.parametrize('depth, freeze_s', [(1000, 0.0), (10, 0.1)],
                         ids=['loaded', 'loaded_and_starved'])
def test_losses_in_the_log_equal_the_recorders_count(ros_context, ros_domain, tmp_path,
                                                     depth, freeze_s):
    data = yaml.safe_load(open(load_scenario('oe_astro_nextsat').source))
    data['environment'] = {}  # torque-free: the node's fastest case
    scenario = tmp_path / 'free.yaml'
    scenario.write_text(yaml.safe_dump(data))
    live = tmp_path / 'live'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    probe = Node('loss_probe', context=ros_context)
    seen = []
    probe.create_subscription(DiagnosticArray, '/diagnostics', lambda m: seen.extend(
        {kv.key: kv.value for kv in s.values} for s in m.status if 'recorder' in s.name), 10)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(probe)
    hog = subprocess.Popen([sys.executable, '-c', HOG])
    output = open(tmp_path / 'recorder.out', 'w+')
    recorder = subprocess.Popen([BIN / 'recorder_node', '--ros-args', '-p', f'output:={live}',
                                 '-p', 'discovery_period_s:=0.1'], env=env,
                                stdout=output, stderr=subprocess.STDOUT, text=True)
    try:
        _run_sim_while_freezing(probe, executor, recorder, env, scenario, depth, freeze_s)
        hog.kill()
        _wait_settled(executor, seen)
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=60)
        output.seek(0)
        assert recorder.returncode == 0, output.read()
    finally:
        for proc in (hog, recorder):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        probe.destroy_node()
        executor.shutdown()
    _compare(live, lossless=freeze_s == 0.0)


def _spin_until(executor, predicate, timeout=120.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, 'condition not reached in time'
        executor.spin_once(timeout_sec=0.05)


def _run_sim_while_freezing(probe, executor, recorder, env, scenario, depth, freeze_s):
    """sim_node starts paused; it is let go once the recorder subscribes to its topics."""
    log = open(scenario.parent / 'sim_node.out', 'w+')  # shown if the node fails
    sim = subprocess.Popen([BIN / 'sim_node', '--ros-args', '-p', f'scenario:={scenario}',
                            '-p', 'real_time_factor:=0.0', '-p', f'duration_s:={STEPS / 100}',
                            '-p', f'state_depth:={depth}', '-p', 'name_check_s:=0.0',
                            '-p', 'start_paused:=true', '-p', 'status_period_s:=0.0'], env=env,
                           stdout=log, stderr=subprocess.STDOUT, text=True)
    stop = threading.Event()
    freezer = threading.Thread(target=_freeze_now_and_then, args=(recorder, stop, freeze_s))
    try:
        _spin_until(executor, lambda: all(
            any(i.node_name == 'recorder_node' for i in probe.get_subscriptions_info_by_topic(t))
            for t in ('/refuel/attitude', '/refuel/torque/total', '/clock')))
        client = probe.create_client(SetBool, '/refuel/pause')
        _spin_until(executor, client.service_is_ready)
        future = client.call_async(SetBool.Request(data=False))
        _spin_until(executor, future.done)
        freezer.start()
        code = sim.wait(timeout=300)
        log.seek(0)
        assert code == 0, log.read()[-3000:]
    finally:
        stop.set()
        if freezer.is_alive():
            freezer.join()
        recorder.send_signal(signal.SIGCONT)
        if sim.poll() is None:
            sim.kill()
            sim.wait()


def _compare(live, lossless):
    """Free running, sim_node publishes every step once, stamped k * 10 ms: the ground truth
    is every such stamp between a topic's first and last recorded one."""
    live = BagReader(live)
    custom = yaml.safe_load(open(live.path / 'metadata.yaml'))[
        'rosbag2_bagfile_information']['custom_data']
    for topic in live.topics:
        if topic in ('/refuel/transfer', '/refuel/energy', '/refuel/markers') or \
                not topic.startswith('/refuel/') and topic != '/clock':
            continue  # transfer and energy have no header stamp; markers go at a wall rate
        got = set(_stamps(live, topic))
        first, last = min(got), max(got)
        assert last - first >= 0.9 * STEPS * STEP_NS, topic  # most of the run was recorded
        missing = [t for t in range(first, last + 1, STEP_NS) if t not in got]
        counted = int(custom[f'messages_lost {topic}'])
        events = int(custom[f'messages_lost_events {topic}'])
        print(f'{topic}: {len(missing)} missing in the log, {counted} counted, {events} by '
              f'the events, of {len(got) + len(missing)}')  # shown with pytest -s
        assert len(missing) == counted, (topic, len(missing), counted)
        if lossless and topic != '/clock':
            assert counted == 0, topic
