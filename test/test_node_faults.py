"""sim_node in its own process under faults a user meets: a twin of the same name, a disk that
fills up, a log directory that cannot be made, and Ctrl-C pressed twice."""
import os
import re
import resource
import signal
import subprocess
import sys
import time

import pytest

from refuel_ros.log import BagReader
from refuel_ros.log.repair import repair

from test_sim_node_process import _start, _wait_for_line

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros


@pytest.mark.parametrize('first_window', ['0.0', '120.0'])
def test_a_second_node_of_the_same_name_refuses_to_run(ros_domain, first_window):
    """The newer of two same-named nodes stops, also while the older one is still in its own
    check window (the older then hears the newer's age on /diagnostics and stays)."""
    first = _start(ros_domain, '-p', 'real_time_factor:=1.0', '-p',
                   f'name_check_s:={first_window}', '-p', 'status_period_s:=0.2')
    try:
        _wait_for_line(first, 'moved')  # stepping and publishing
        # A long window: discovery of a running peer takes seconds on a loaded machine.
        second = _start(ros_domain, '-p', 'name_check_s:=120.0')
        out, _ = second.communicate(timeout=150)
        assert second.returncode == 2, out
        fatal = [line for line in out.splitlines() if '[FATAL]' in line]
        assert len(fatal) == 1 and 'another node named /sim_node' in fatal[0]
        assert '__ns:=' in fatal[0] and 'Traceback' not in out
        renamed = _start(ros_domain, '-r', '__node:=sim2', '-p', 'name_check_s:=0.0',
                         '-p', 'duration_s:=0.5', '-p', 'real_time_factor:=0.0')
        out, _ = renamed.communicate(timeout=60)
        assert renamed.returncode == 0, out
        _wait_for_line(first, 'moved')
        assert first.poll() is None  # the older one runs on
    finally:
        first.send_signal(signal.SIGINT)
        out, _ = first.communicate(timeout=30)
    assert first.returncode == 0, out


def test_a_full_disk_ends_the_recording_not_the_run(ros_domain, tmp_path):
    """RLIMIT_FSIZE stands in for a full disk: the write fails with EFBIG (Python ignores
    SIGXFSZ). The node says so in one line, simulates to the end, exits 1, and the log up
    to the failure is recovered by refuel log repair."""
    log = tmp_path / 'rec'
    limit = 1 << 20

    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    env_log = dict(ROS_LOG_DIR=str(tmp_path / 'roslog'))
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', 'duration_s:=150.0',
                  '-p', f'record:={log}', '-p', 'name_check_s:=0.0',
                  '-p', 'status_period_s:=0.0', preexec_fn=small_disk, env=env_log)
    out, _ = proc.communicate(timeout=300)
    assert proc.returncode == 1, out
    errors = [line for line in out.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and 'recording stopped, simulation goes on' in errors[0], out
    assert 'File too large' in errors[0] and 'refuel log repair' in errors[0]
    assert 'duration 150 s reached' in out and 'Traceback' not in out
    kept = repair(log).messages
    bag = BagReader(log)
    steps = bag.counts['/clock']
    assert kept > 1000 and 0 < steps < 15001  # cut short, not the whole run
    assert bag.counts['/refuel/attitude'] in (steps - 1, steps, steps + 1)


@pytest.mark.parametrize('where', ['/proc/refuel_log', 'FILE/log', '/sys/refuel_log'])
def test_a_log_directory_that_cannot_be_made_is_one_line(ros_domain, tmp_path, where):
    afile = tmp_path / 'afile'
    afile.write_text('x')
    path = where.replace('FILE', str(afile))
    node = _start(ros_domain, '-p', f'record:={path}', '-p', 'name_check_s:=0.0')
    out, _ = node.communicate(timeout=60)
    assert node.returncode == 2 and len(out.strip().splitlines()) == 1, out
    assert f'{path}: cannot create a log here' in out
    cli = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', '--duration', '5',
                          '--out', path], capture_output=True, text=True, timeout=60)
    assert cli.returncode == 2 and cli.stderr.count('\n') == 1, cli.stderr
    assert f'{path}: cannot create a log here' in cli.stderr


def test_a_full_disk_in_refuel_simulate_is_one_line(tmp_path):
    def small_disk():
        resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 20, 1 << 20))
    out = tmp_path / 'sim'
    cli = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', 'trmm_100',
                          '--out', str(out)], capture_output=True, text=True, timeout=120,
                         preexec_fn=small_disk)
    # one line of error; progress lines come every 5 s on a pipe, as many as the run lasted
    lines = [line for line in cli.stderr.splitlines()
             if not re.match(r'(simulating|writing log): [\d.]+ %, \d+ s$', line)]
    assert cli.returncode == 2 and len(lines) == 1, cli.stderr
    assert 'writing failed: File too large' in lines[0] and 'Traceback' not in cli.stderr
    assert repair(out).messages > 0


@pytest.mark.parametrize('trial', range(3))
def test_a_second_signal_while_stopping_still_finishes_the_log(ros_domain, tmp_path, trial):
    """SIGINT then SIGTERM back to back (two kinds, so the kernel cannot merge them into
    one): the second lands before or during finalising; the log is finished all the same."""
    log = tmp_path / 'rec'
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', f'record:={log}',
                  '-p', 'name_check_s:=0.0', '-p', 'status_period_s:=0.2')
    for _ in range(trial + 2):  # a longer run each trial: more to finalise
        _wait_for_line(proc, 'moved')
    proc.send_signal(signal.SIGINT)
    proc.send_signal(signal.SIGTERM)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, out
    assert 'Traceback' not in out and out.count('stopped by 2 signals') == 1
    _assert_complete(log)


def test_ctrl_c_twice_during_finalising_still_finishes_the_log(ros_domain, tmp_path):
    log = tmp_path / 'rec'
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', f'record:={log}',
                  '-p', 'name_check_s:=0.0', '-p', 'status_period_s:=0.2')
    _wait_for_line(proc, 'moved')
    _wait_for_line(proc, 'moved')
    proc.send_signal(signal.SIGINT)
    _wait_for_line(proc, 'finalising the recording')
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode in (0, 130), out  # 0: it had finished before the second landed
    assert 'Traceback' not in out
    _assert_complete(log)


def test_a_failure_while_finalising_is_an_error_and_exit_1(ros_domain, tmp_path):
    """The issue's second reproduction: the .mcap is complete but metadata.yaml cannot be
    written (a directory in the way of its temporary file stands in for the full disk: the
    same open() fails). The node says so at ERROR, naming metadata.yaml, and exits 1; no
    empty metadata.yaml is left, and refuel log repair writes it."""
    log = tmp_path / 'rec'
    proc = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', f'record:={log}',
                  '-p', 'name_check_s:=0.0', '-p', 'status_period_s:=0.2')
    _wait_for_line(proc, 'moved')
    _wait_for_line(proc, 'moved')
    (log / '.metadata.yaml.tmp').mkdir()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, out
    errors = [line for line in out.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and f'{log / "metadata.yaml"}: writing failed' in errors[0], out
    assert 'rec_0.mcap is complete' in errors[0] and 'Traceback' not in out
    assert not (log / 'metadata.yaml').exists()
    (log / '.metadata.yaml.tmp').rmdir()
    assert repair(log).action == 'metadata'
    _assert_complete(log)


def test_a_failure_while_the_recorder_finalises_is_an_error_and_exit_1(ros_domain, tmp_path):
    log = tmp_path / 'rec'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), PYTHONUNBUFFERED='1')
    sim = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', 'name_check_s:=0.0',
                 '-p', 'status_period_s:=0.0')
    recorder = subprocess.Popen(
        [os.path.join(os.path.dirname(sys.executable), 'recorder_node'), '--ros-args',
         '-p', f'output:={log}', '-p', 'discovery_period_s:=0.1', '-p', 'status_period_s:=0.2'],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        _wait_for_line(recorder, 'recording /refuel/attitude')
        (log / '.metadata.yaml.tmp').mkdir()
        recorder.send_signal(signal.SIGINT)
        out, _ = recorder.communicate(timeout=60)
    finally:
        sim.send_signal(signal.SIGINT)
        sim.communicate(timeout=30)
    assert recorder.returncode == 1, out
    errors = [line for line in out.splitlines() if '[ERROR]' in line]
    assert len(errors) == 1 and 'metadata.yaml: writing failed' in errors[0], out
    assert 'Traceback' not in out
    (log / '.metadata.yaml.tmp').rmdir()
    assert repair(log).action == 'metadata' and '/refuel/attitude' in BagReader(log).topics


def _assert_complete(log):
    bag = BagReader(log)  # complete: summary written, and metadata.yaml beside it
    assert (log / 'metadata.yaml').is_file()
    # every step recorded whole: as many clocks as states (how many steps a loaded machine
    # ran before the signal is not the point, so no wall-time count is assumed)
    assert bag.counts['/clock'] == bag.counts['/refuel/attitude'] >= 1


def test_a_huge_description_is_cut_short_in_the_start_line(ros_domain, tmp_path):
    import yaml
    from refuel_ros.scenario import load_scenario
    data = yaml.safe_load(open(load_scenario('trmm_100').source))
    data['description'] = 'very long description ' * 10000  # 220 kB, under the file cap
    path = tmp_path / 'long.yaml'
    path.write_text(yaml.safe_dump(data))
    proc = _start(ros_domain, '-p', f'scenario:={path}', '-p', 'duration_s:=0.1',
                  '-p', 'real_time_factor:=0.0', '-p', 'name_check_s:=0.0')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0, out[:2000]
    start = next(line for line in out.splitlines() if 'scenario trmm_100' in line)
    assert len(start) < 400 and '…' in start


def test_a_full_disk_stops_recorder_node_with_one_line(ros_domain, tmp_path):
    log = tmp_path / 'rec'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))

    def small_disk():  # room for the first chunk (at most 1 MiB and a message) whatever the
        # machine's speed: at 256 KiB a fast one filled the disk inside it, before any flush
        resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 21, 1 << 21))
    recorder = subprocess.Popen(
        [os.path.join(os.path.dirname(sys.executable), 'recorder_node'), '--ros-args',
         '-p', f'output:={log}', '-p', 'discovery_period_s:=0.1'], env=env,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, preexec_fn=small_disk)
    sim = _start(ros_domain, '-p', 'real_time_factor:=0.0', '-p', 'name_check_s:=0.0',
                 '-p', 'status_period_s:=0.0')
    try:
        out, _ = recorder.communicate(timeout=120)  # it stops by itself when the disk is full
    finally:
        sim.send_signal(signal.SIGINT)
        sim.communicate(timeout=30)
    assert recorder.returncode == 2, out
    fatal = [line for line in out.splitlines() if '[FATAL]' in line]
    assert len(fatal) == 1 and 'writing failed: File too large' in fatal[0], out
    assert 'finalised' not in out and 'Traceback' not in out
    assert repair(log).messages > 0


def _loading_rcl(pid):
    """True once librcl is mapped: entry.py installs the signal flag before it imports the
    node, so from here on the node is importing or being built, not yet running."""
    with open(f'/proc/{pid}/maps') as f:
        return any('librcl.so' in line for line in f)


def test_ctrl_c_during_start_up_stops_the_node(ros_domain, tmp_path):
    """The flag handler is in place before rclpy and the node are imported (about a second):
    a Ctrl-C then is not lost (it was: the node ran on to its duration); the node stops as
    soon as it is built, with status 0 and its log finished."""
    log = tmp_path / 'rec'
    proc = _start(ros_domain, '-p', 'duration_s:=100000.0', '-p', f'record:={log}',
                  '-p', 'name_check_s:=0.0')
    deadline = time.monotonic() + 30
    while not _loading_rcl(proc.pid):
        assert time.monotonic() < deadline and proc.poll() is None
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0 and 'Traceback' not in out, out
    assert BagReader(log).counts['/clock'] >= 1  # step 0, finalised


@pytest.mark.parametrize('ros_args', [['-p', 'record:='], ['-r', 'bad'], ['-p']])
def test_malformed_ros_arguments_end_without_a_traceback(ros_domain, ros_args):
    proc = _start(ros_domain, *ros_args)
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2 and 'Traceback' not in out, out
    fatal = [line for line in out.splitlines() if '[FATAL]' in line]
    assert len(fatal) == 1 and 'bad ROS arguments' in fatal[0]
    assert len(out.strip().splitlines()) <= 3  # rcl's own ERROR/WARN lines come first


def test_the_older_node_stays_when_a_younger_twin_skips_the_check(ros_domain):
    """A twin started with name_check_s:=0 does not stop itself; the older node, still in its
    window, heard its age and knows it is the younger: it reports ERROR and runs on (it used
    to stop after 10 s)."""
    from refuel_ros.ros.sim_node import NameCheck
    first = _start(ros_domain, '-p', 'name_check_s:=600.0', '-p', 'status_period_s:=0.5')
    second = None
    try:
        _wait_for_line(first, 'moved')
        second = _start(ros_domain, '-p', 'name_check_s:=0.0', '-p', 'status_period_s:=0.0')
        _wait_for_line(first, '2 nodes named /sim_node on this domain', timeout=120)
        for _ in range(int(2 * (NameCheck.UNKNOWN_S + 2))):  # status lines, 0.5 s apart
            _wait_for_line(first, 'moved')
        assert first.poll() is None and second.poll() is None
    finally:
        for proc in (first, second):
            if proc is not None:
                proc.send_signal(signal.SIGINT)
                proc.communicate(timeout=30)
    assert first.returncode == 0 and second.returncode == 0


def test_a_bad_value_for_an_rclpy_parameter_is_a_parameter_error(ros_domain):
    proc = _start(ros_domain, '-p', 'use_sim_time:=maybe')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2 and 'Traceback' not in out, out
    assert 'bad parameter' in out and 'internal error' not in out
