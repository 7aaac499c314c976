"""The refuel command: runs, summary, and errors without tracebacks."""
import csv
import subprocess
import sys

import pytest

from refuel_ros.cli import main
from refuel_ros.log import BagReader


def test_simulate_default_scenario_writes_log_and_summary(tmp_path, capsys):
    out = tmp_path / 'demo'
    assert main(['simulate', '--duration', '120', '--out', str(out)]) == 0
    text = capsys.readouterr().out
    assert 'scenario      oe_astro_nextsat' in text
    assert '|H| change' in text and 'transferred   1.200 kg' in text
    assert 'external torques: gravity_gradient, drag, srp' in text
    bag = BagReader(out)
    assert bag.counts['/refuel/attitude'] == 121
    assert bag.metadata['refuel_ros']['generator'] == 'refuel simulate'


def test_fixed_step_run_reports_event(capsys):
    assert main(['simulate', 'oe_astro_nextsat', '--step', '0.1', '--duration', '1500',
                 '--rate', '0.1']) == 0
    assert 'flow stopped  at t = 1450.000 s: amount transferred' in capsys.readouterr().out


@pytest.mark.process
def test_errors_exit_2_with_one_line_and_no_traceback(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('version: 1\nname: x\nbodies: 3\n')
    proc = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip() == f'refuel: error: {bad}: bodies: must be a non-empty list'
    assert 'Traceback' not in proc.stderr


def test_scenarios_lists_descriptions(capsys):
    assert main(['scenarios']) == 0
    assert 'trmm_55 ' in capsys.readouterr().out


def test_sweep_runs_each_value_and_writes_a_log_per_run(tmp_path, capsys, monkeypatch):
    """With the environment on (batched in orbit): every value its row and its log."""
    from refuel_ros.study import execute
    monkeypatch.setattr(execute, 'MIN_BATCH', 2)  # in this process (--workers 1)
    assert main(['sweep', 'oe_astro_nextsat', '--set', 'transfer.rate=0.01,0.05',
                 '--duration', '1500', '--rate', '0.1', '--out', str(tmp_path), '--logs',
                 '--workers', '1']) == 0
    out = capsys.readouterr()
    assert '(2 batched, 0 one at a time, 0 failed)' in out.out + out.err
    rows = list(csv.DictReader(open(tmp_path / 'summary.csv')))
    assert [r['transfer.rate'] for r in rows] == ['0.01', '0.05']
    assert all(float(r['transferred_kg']) == 14.5 for r in rows)
    assert {'torque_gravity_gradient_peak_nm', 'torque_drag_rms_nm'} <= set(rows[0])
    assert (tmp_path / 'logs' / 'run_000001' / 'metadata.yaml').is_file()
    assert not (tmp_path / 'logs' / '.partial').exists()  # staging gone once all finished


def test_sweep_rejects_unknown_keys(tmp_path, capsys):
    assert main(['sweep', 'oe_astro_nextsat', '--set', 'transfer.speed=1,2',
                 '--out', str(tmp_path)]) == 2
    assert 'transfer.speed' in capsys.readouterr().err


@pytest.mark.parametrize('value, said', [
    ('0x' + 'f' * 4000, 'is too large for a number'),  # str() of it raised (4 300 digits)
    ('0b' + '1' * 20000, 'is too large for a number'),
    ('9' * 5000, 'is too large for a number (more than 4 300 digits)'),
    ('!!set [1]', 'is not a comma-separated list of YAML scalars')])
def test_sweep_set_refuses_a_value_no_scenario_can_hold_in_one_line(value, said, tmp_path,
                                                                    capsys):
    """Issue 22: `--set some.mass=0x` and 4 000 f's was a ValueError traceback."""
    assert main(['sweep', 'centaur_10', '--set', f'transfer.rate={value}',
                 '--out', str(tmp_path / 'x')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and said in err[0] and len(err[0]) < 300, err


def test_a_tiny_transfer_rate_is_named_not_a_duration_nobody_gave(tmp_path, capsys):
    """Issue 22: rate 1e-300 said `--duration must be in (0, 1e+09] s, got 9.79e+302`."""
    import yaml
    from refuel_ros.scenario import load_scenario
    data = yaml.safe_load(open(load_scenario('centaur_10').source))
    data['transfer']['rate'] = 1e-300
    path = tmp_path / 'slow.yaml'
    path.write_text(yaml.safe_dump(data))
    for argv in (['simulate', str(path)], ['sweep', str(path), '--out', str(tmp_path / 's')]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert 'transfer.rate 1e-300 kg/s' in err and 'give --duration' in err, err
        assert '--duration must be' not in err
    assert main(['simulate', str(path), '--duration', '1', '--out', str(tmp_path / 'o')]) == 0


@pytest.mark.parametrize('duration, rate', [(2.5, 1.0), (0.5, 1.0), (10.0, 3.0)])
def test_simulate_ends_at_the_duration_asked_for(duration, rate, tmp_path):
    out = tmp_path / 'x'
    assert main(['simulate', 'oe_astro_nextsat', '--duration', str(duration), '--rate',
                 str(rate), '--out', str(out)]) == 0
    t = [ns for _, ns, _ in BagReader(out).raw_messages(['/refuel/attitude'])]
    assert t[-1] == round(duration * 1e9) and t[0] == 0


@pytest.mark.ros
@pytest.mark.parametrize('name', ['2024', 'yes', '1e3'])
def test_record_takes_paths_that_yaml_would_read_as_numbers(name, tmp_path, ros_domain):
    import os
    import signal

    from processes import LineReader
    pytest.importorskip('rclpy')
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain), PYTHONUNBUFFERED='1')
    proc = subprocess.Popen([sys.executable, '-m', 'refuel_ros', 'record', name], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, stdin=subprocess.DEVNULL)
    try:
        LineReader(proc).wait_for(f'recording to {name}')
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
    assert proc.returncode == 0
    assert (tmp_path / name / 'metadata.yaml').is_file()


def test_info_says_what_wrote_a_log_and_nothing_it_does_not_know(tmp_path, capsys):
    """Issue 25: info printed `(sim_node, ?)` and, for a recorder's log, `scenario None`."""
    from refuel_ros.log import BagWriter
    from refuel_ros.log.offline import run_metadata
    from refuel_ros.scenario import load_scenario
    scenario = load_scenario('trmm_100')
    logs = {'node': run_metadata(scenario, generator='sim_node', integrator='RK4 dt=0.01'),
            'recorder': {'generator': 'recorder_node'}, 'bare': {}}
    for name, meta in logs.items():
        BagWriter(tmp_path / name, meta).close()
    out = {}
    for name in logs:
        assert main(['info', str(tmp_path / name)]) == 0
        out[name] = capsys.readouterr().out
    assert 'scenario  trmm_100  (sim_node, RK4 dt=0.01)' in out['node']
    assert 'written   by recorder_node (no scenario' in out['recorder']
    assert 'None' not in ''.join(out.values()) and '?' not in ''.join(out.values())
    assert out['bare'].startswith('log ') and len(out['bare'].splitlines()) == 1
