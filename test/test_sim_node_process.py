"""sim_node as users start it: the console script in its own process, stopped by a signal."""
import os
import re
import shutil
import signal
import subprocess
import sys

import pytest

from processes import LineReader
from refuel_ros.log import BagReader

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros


def _start(ros_domain, *ros_args, env=None, preexec_fn=None):
    exe = shutil.which('sim_node', path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip('sim_node console script not installed (pip install -e .)')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), PYTHONUNBUFFERED='1', **(env or {}))
    return subprocess.Popen([exe, '--ros-args', *ros_args], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, preexec_fn=preexec_fn,
                            stdin=subprocess.DEVNULL)


def _sim_time(status):
    """The sim time (s) of the last status line ('t =    1.23 s  rtf ...  moved ...')."""
    return float(re.search(r't = +([-0-9.e+]+) s', status.splitlines()[-1]).group(1))


def _wait_for_line(proc, text, timeout=30.0):
    """Read the child's output until a line contains text; return everything read so far."""
    if not hasattr(proc, 'reader'):
        proc.reader = LineReader(proc)
    return proc.reader.wait_for(text, timeout)


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_node_cleanly_and_finalises_recording(ros_domain, tmp_path, sig):
    log = tmp_path / 'rec'
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', f'record:={log}',
                  '-p', 'status_period_s:=0.2')
    while _sim_time(_wait_for_line(proc, 'moved')) < 0.5:  # its own status: 50 steps and
        pass  # more (two status lines 0.4 s apart were 9 steps on a loaded machine)
    proc.send_signal(sig)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert 'Traceback' not in out
    bag = BagReader(log)
    assert bag.counts['/refuel/attitude'] == bag.counts['/clock'] > 10
    assert bag.metadata['refuel_ros']['generator'] == 'sim_node'
    assert '/refuel/control_torque' in bag.topics


def test_bad_scenario_exits_2_with_one_fatal_line(ros_domain):
    proc = _start(ros_domain, '-p', 'scenario:=no_such_case')
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert "no built-in scenario 'no_such_case'" in out and 'Traceback' not in out


def test_duration_ends_the_run_with_status_0(ros_domain):
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', 'duration_s:=2.0')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0 and 'duration 2 s reached' in out
    # /tf as far as this install allows: tf2_msgs present, the node publishes it; absent
    # (the PyPI wheels), it says so once and runs on
    import importlib.util
    if importlib.util.find_spec('tf2_msgs') is None:
        assert out.count('tf2_msgs is not installed: /tf and /tf_static are not') == 1, out


@pytest.mark.parametrize('arg, text', [
    ('duration_s:=soon', 'parameter duration_s must be a number'),
    ('rate_hz:=-5.0', 'parameter rate_hz'),
    # issue 22: 1e-9 was accepted and printed 549 status lines in 12 s
    ('status_period_s:=0.000000001',
     'parameter status_period_s must be 0 (none) or at least 0.1 s, got 1e-09'),
])
def test_bad_parameter_exits_2_with_a_clear_line(ros_domain, arg, text):
    proc = _start(ros_domain, '-p', arg)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2, out
    assert text in out and 'Traceback' not in out


def test_a_step_shorter_than_a_thruster_s_min_on_time_is_warned_at_start(ros_domain):
    proc = _start(ros_domain, '-p', 'scenario:=oe_astro_nextsat_gnc', '-p', 'rate_hz:=200',
                  '-p', 'real_time_factor:=0', '-p', 'duration_s:=0.1', '-p', 'name_check_s:=0')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    warned = [line for line in out.splitlines() if 'can never fire' in line]
    assert len(warned) == 1 and '[WARN]' in warned[0] and 'lower rate_hz' in warned[0], out


def test_integers_work_for_double_parameters(ros_domain):
    """-p rate_hz:=100 as a user types it: every double parameter takes an integer."""
    proc = _start(ros_domain, '-p', 'real_time_factor:=0', '-p', 'duration_s:=2',
                  '-p', 'rate_hz:=100', '-p', 'max_control_torque:=5')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out
    assert 'duration 2 s reached' in out and '100 Hz' in out


def test_pause_resume_step_and_reset_each_log_one_line(ros_domain, ros_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_srvs.srv import SetBool, Trigger
    proc = _start(ros_domain, '-p', 'start_paused:=true', '-p', 'status_period_s:=0.0')
    node = Node('caller', context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        _wait_for_line(proc, 'paused until refuel/pause')
        calls = [(Trigger, '/refuel/step', Trigger.Request(), 'stepped to t = 0.010000 s'),
                 (SetBool, '/refuel/pause', SetBool.Request(data=False), 'running at t = '),
                 (SetBool, '/refuel/pause', SetBool.Request(data=True), 'paused at t = '),
                 (Trigger, '/refuel/reset', Trigger.Request(), 'reset at t = ')]
        for srv, name, request, line in calls:
            client = node.create_client(srv, name)
            assert client.wait_for_service(timeout_sec=30.0)
            future = client.call_async(request)
            executor.spin_until_future_complete(future, timeout_sec=30.0)
            assert future.result().success, name
            out = _wait_for_line(proc, line)
            assert out.count('\n') == 1, out  # exactly that one line for that one call
    finally:
        executor.shutdown()
        node.destroy_node()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)


def test_identical_runs_give_byte_identical_logs(ros_domain, tmp_path):
    """Fast CDR's uninitialised padding is zeroed in what the node records and publishes:
    no heap bytes in a log, and the same run twice gives the same bytes."""
    from refuel_ros.log import types
    logs = []
    for name in ('one', 'two'):
        logs.append(tmp_path / name)
        proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', 'duration_s:=2',
                      '-p', f'record:={logs[-1]}', '-p', 'markers_hz:=0', '-p', 'name_check_s:=0')
        out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0, out
    one, two = BagReader(logs[0]), BagReader(logs[1])
    for topic, msgtype in one.topics.items():
        if topic == '/diagnostics':  # wall-clock values (achieved real-time factor)
            continue
        a = [d for _, _, d in one.raw_messages([topic])]
        assert a == [d for _, _, d in two.raw_messages([topic])], topic
        for data in a:  # every padding byte zero: rosbags' encoding, which writes zeros
            clean = types.serialize(types.deserialize(data, msgtype), msgtype)
            assert data == clean + bytes(-len(clean) % 4), topic
