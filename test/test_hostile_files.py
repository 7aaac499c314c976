"""Hostile and careless scenario files, through both entry points (`refuel simulate` and
sim_node): each ends in bounded time with status 2 and exactly one line, never echoing the
file's content. The files are made here, not shipped."""
import os
import shutil
import subprocess
import sys
import time

import pytest
import yaml

from refuel_ros.scenario import load_scenario

SECRET = 'TOPSECRET-3f9a'  # must never appear in any message
BOUND_S = 30.0  # per case, generous for a loaded 2-core machine; today's worst is ~3 s


def _mission():
    return yaml.safe_load(open(load_scenario('trmm_100').source))


def _edited(edit):
    data = _mission()
    edit(data)
    return yaml.safe_dump(data)


def _laughs(levels=9):
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        lines.append(f'a{i}: &a{i} [' + ', '.join([f'*a{i - 1}'] * 9) + ']')
    return '\n'.join(lines) + '\n'


def _body(key, value):
    return lambda d: d['bodies'][0].update({key: value})


def _tank(key, value):
    return lambda d: d['tanks'][0].update({key: value})


TEXT_CASES = {
    'billion_laughs': _laughs(),
    'many_keys': ''.join(f'k{i}: {i}\n' for i in range(20000)),  # linear duplicate check
    'duplicate_key': 'version: 1\nname: a\nname: b\n',
    'deep_flow': '[' * 5000 + ']' * 5000,
    'deep_block': ''.join(' ' * i + f'k{i}:\n' for i in range(1500)),
    'int_400_digits': _edited(_body('mass', int('9' * 400))),
    'int_5000_digits': 'version: ' + '9' * 5000 + '\n',
    # issue 22: hex, octal and binary integers have no 4 300-digit cap in int(), but str()
    # of them has: each was a ValueError traceback
    'hex_4000_f': _edited(_body('mass', 0)).replace('mass: 0', 'mass: 0x' + 'f' * 4000, 1),
    'binary_version': 'version: 0b' + '1' * 20000 + '\n',
    'set_tag_on_a_sequence': 'version: 1\nname: !!set [a, b]\n',
    'mass_1e308': _edited(_body('mass', 1e308)),
    'mass_tiny': _edited(_body('mass', 5e-324)),
    'fuel_1e308': _edited(_tank('fuel', 1e308)),
    'omega_1e308': _edited(lambda d: d['attitude'].update(angular_velocity=[1e308, 0, 0])),
    'position_1e300': _edited(_body('position', [1e300, 0, 0])),
    'rate_1e308': _edited(lambda d: d['transfer'].update(max_rate=1e308, rate=1e300)),
    'python_tag': '!!python/object/apply:os.system ["echo pwned"]\n',
    'empty': '',
    'comment_only': '# nothing here\n',
    'scalar': f'{SECRET}\n',
    'list': f'- {SECRET}\n- 2\n',
    'tab_indent': f'version: 1\nname:\n\t{SECRET}\n',
    'secret_text': f'user=admin\npassword: {SECRET}: x\n',
    'unclosed': f'version: 1\nname: "{SECRET}\n',
    'bad_date': _edited(lambda d: d['orbit'].update(epoch='2020-13-45T00:00:00Z')),
    'schedule_inf': _edited(lambda d: d.update(thrusters=[{
        'name': 't', 'body': d['bodies'][0]['name'], 'position': [0, 0, 0],
        'direction': [1, 0, 0], 'thrust': 1.0, 'schedule': [[0, float('inf')]]}])),
    'too_big': '# ' + 'x' * (300 << 10) + '\n',
    'windows_10000': _edited(lambda d: d.update(thrusters=[{  # 230 KB: ran for hours
        'name': 't', 'body': d['bodies'][0]['name'], 'position': [0, 0, 0],
        'direction': [1, 0, 0], 'thrust': 1.0,
        'schedule': [[i, i + 0.5] for i in range(10000)]}])),
}
BYTE_CASES = {
    'latin1': f'version: 1\nname: caf\xe9 {SECRET}\n'.encode('latin-1'),
    'nul_bytes': b'version: 1\x00\x00\nname: x\n',
    'binary': bytes(range(256)) * 4,
}


@pytest.fixture(scope='module')
def corpus(tmp_path_factory):
    """{case: path}; special files (FIFO, /dev/zero, a directory, a missing file) included."""
    root = tmp_path_factory.mktemp('hostile')
    paths = {}
    for name, text in TEXT_CASES.items():
        paths[name] = root / f'{name}.yaml'
        paths[name].write_text(text, encoding='utf-8')
    for name, data in BYTE_CASES.items():
        paths[name] = root / f'{name}.yaml'
        paths[name].write_bytes(data)
    paths.update(_special_files(root, '.yaml'))
    paths['missing'] = root / 'missing.yaml'
    return paths


def _special_files(root, suffix):
    """A FIFO (reading it blocks), a link to /dev/zero (never ends), a directory."""
    made = {'fifo': root / f'fifo{suffix}', 'dev_zero': root / f'zero{suffix}',
            'directory': root / f'dir{suffix}'}
    os.mkfifo(made['fifo'])
    made['dev_zero'].symlink_to('/dev/zero')
    made['directory'].mkdir()
    return made


def _check(case, proc, out, elapsed):
    lines = [line for line in out.splitlines() if line.strip()]
    assert proc.returncode == 2, f'{case}: status {proc.returncode}\n{out}'
    assert len(lines) == 1, f'{case}: {len(lines)} lines\n{out}'
    assert SECRET not in out and 'Traceback' not in out, f'{case}: {out}'
    assert elapsed < BOUND_S, f'{case}: {elapsed:.1f} s'
    return lines[0]


def _run_all(commands, parallel=3):
    """Run {case: argv} a few at a time; {case: (proc, output, seconds)}."""
    results, pending = {}, list(commands.items())
    running = []
    env = dict(os.environ, PYTHONUNBUFFERED='1')
    while pending or running:
        while pending and len(running) < parallel:
            case, argv = pending.pop()
            proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL, text=True, env=env)
            running.append((case, proc, time.monotonic()))
        case, proc, start = running.pop(0)
        try:
            out, _ = proc.communicate(timeout=BOUND_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            out = proc.communicate()[0] + '\n[killed: no answer in time]'
        results[case] = (proc, out, time.monotonic() - start)
    return results


@pytest.mark.process
def test_refuel_simulate_refuses_each_hostile_file_in_one_line(corpus):
    results = _run_all({case: [sys.executable, '-m', 'refuel_ros', 'simulate', str(path)]
                        for case, path in corpus.items()})
    for case, (proc, out, elapsed) in sorted(results.items()):
        line = _check(case, proc, out, elapsed)
        assert line.startswith('refuel: error: '), f'{case}: {line}'
        assert str(corpus[case]) in line or case == 'missing', f'{case}: {line}'


@pytest.mark.ros
def test_sim_node_refuses_each_hostile_file_in_one_line(corpus, ros_domain, monkeypatch):
    pytest.importorskip('rclpy')
    exe = shutil.which('sim_node', path=os.path.dirname(sys.executable))
    if exe is None:
        pytest.skip('sim_node console script not installed (pip install -e .)')
    monkeypatch.setenv('ROS_DOMAIN_ID', str(ros_domain))  # inherited by the children below
    results = _run_all({case: [exe, '--ros-args', '-p', f'scenario:={path}']
                        for case, path in corpus.items()})
    for case, (proc, out, elapsed) in sorted(results.items()):
        line = _check(case, proc, out, elapsed)
        assert '[FATAL]' in line and '[sim_node]' in line, f'{case}: {line}'


@pytest.mark.parametrize('case, expected', [
    ('billion_laughs', 'more than 100000 values once aliases are expanded'),
    ('duplicate_key', ":3:1: not valid YAML: duplicate key 'name'"),
    ('deep_flow', 'nested too deeply'),
    ('int_400_digits', 'bodies[0].mass: is too large for a number (400 digits)'),
    ('int_5000_digits', 'not valid YAML: an integer of more than 4 300 digits'),
    ('hex_4000_f', 'bodies[0].mass: is too large for a number (more than 4 000 digits)'),
    ('binary_version', 'unsupported version <int of 20000 bits, too long to show>'),
    ('set_tag_on_a_sequence', 'not valid YAML: a tag on a node it does not fit'),
    ('mass_1e308', 'bodies[0].mass: must be in [0.001, 1e+07] kg, got 1e+308'),
    ('mass_tiny', 'bodies[0].mass: must be in [0.001, 1e+07] kg'),
    ('fuel_1e308', 'tanks[0].fuel: must be in [0, 1e+07] kg'),
    ('omega_1e308', 'attitude.angular_velocity.0: must be in [-20, 20] rad/s'),
    ('position_1e300', 'bodies[0].position.0: must be in [-1000, 1000] m'),
    ('rate_1e308', 'transfer.max_rate: must be in (0, 10000] kg/s'),
    ('python_tag', ':1:1: not valid YAML: could not determine a constructor'),
    ('tab_indent', ':3:1: not valid YAML'),
    ('fifo', 'not a regular file'),
    ('dev_zero', 'not a regular file'),
    ('directory', 'not a regular file'),
    ('latin1', 'not UTF-8 text (byte 0xe9 at offset 20)'),
    ('too_big', 'a scenario is at most 262144 bytes'),
    ('schedule_inf', 'firing windows with 0 <= start < end <= 1e+09 s'),
    ('windows_10000', 'thrusters[0].schedule: 10000 firing windows; at most 1000'),
])
def test_each_refusal_says_what_is_wrong(corpus, case, expected):
    from refuel_ros.errors import ScenarioError
    start = time.monotonic()
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(corpus[case]))
    assert expected in str(info.value)
    assert str(corpus[case]) in str(info.value)
    assert time.monotonic() - start < BOUND_S


@pytest.fixture(scope='module')
def bad_logs(tmp_path_factory):
    """Files that are not logs, under the names of logs."""
    root = tmp_path_factory.mktemp('badlogs')
    made = {'junk.mcap': os.urandom(5000), 'empty.mcap': b'',
            'magic_only.mcap': b'\x89MCAP0\r\n', 'text.mcap': f'{SECRET}\n'.encode()}
    paths = {}
    for name, data in made.items():
        paths[name] = root / name
        paths[name].write_bytes(data)
    paths.update(_special_files(root, '.mcap'))
    (paths['directory'] / 'x_0.mcap').write_bytes(os.urandom(3000))  # a log dir of junk
    return paths


@pytest.mark.process
def test_commands_refuse_files_that_are_not_logs_in_one_line(bad_logs):
    commands = {}
    for name, path in bad_logs.items():
        for verb in ('info', 'resim', 'plot'):
            commands[f'{verb} {name}'] = [sys.executable, '-m', 'refuel_ros', verb, str(path)]
    for case, (proc, out, elapsed) in sorted(_run_all(commands).items()):
        line = _check(case, proc, out, elapsed)
        assert line.startswith('refuel: error: '), f'{case}: {line}'


@pytest.mark.parametrize('args, expected', [
    (['--duration', 'inf'], '--duration must be in (0, 1e+09] s'),
    (['--duration', '1e308'], '--duration must be in (0, 1e+09] s'),
    (['--rate', '1e9', '--duration', '10'], 'at most 1000000 samples'),
    (['--step', '1e-300', '--duration', '1'], 'at most 1e+08 steps'),
    (['--rtol', 'inf'], '--rtol must be in'),
    (['--step', 'nan'], 'need a positive step'),
])
@pytest.mark.process
def test_absurd_run_settings_are_one_line(args, expected):
    proc = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', 'trmm_100', *args],
                          capture_output=True, text=True, timeout=BOUND_S)
    assert proc.returncode == 2 and proc.stdout == '', proc.stdout + proc.stderr
    assert proc.stderr.count('\n') == 1 and expected in proc.stderr, proc.stderr


@pytest.mark.parametrize('edit, expected', [
    (lambda d: d['bodies'][0].update(name=f'servicer\n{SECRET}\nx'),
     'bodies[0].name: must be a name'),
    (lambda d: d['attitude'].update({f'bad\n{SECRET}\nkey': 1}), "attitude.'bad\\n"),
    (lambda d: d['orbit'].update(epoch='x' * 200000), "orbit.epoch: must be an ISO 8601"),
    (lambda d: d['environment'].update(drag=[SECRET] * 5000), 'environment.drag: must be'),
    (lambda d: d['bodies'][0].update(name='b' * 200000), 'bodies[0].name: must be a name'),
    (lambda d: d.update(version=True), 'version: unsupported version True'),
])
@pytest.mark.process
def test_bad_values_are_quoted_short_on_one_line(tmp_path, edit, expected):
    """A bad value is quoted so the user can find it, escaped and cut to 60 characters."""
    path = tmp_path / 'bad.yaml'
    path.write_text(_edited(edit))
    proc = subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', str(path)],
                          capture_output=True, text=True, timeout=BOUND_S)
    assert proc.returncode == 2 and proc.stderr.count('\n') == 1, proc.stderr[:500]
    assert expected in proc.stderr and len(proc.stderr) < 500  # quoted, cut short


@pytest.mark.parametrize('argv', [
    ['simulate', 'a' * 3000],
    ['simulate', '/tmp/' + 'b' * 3000 + '.yaml'],
    ['sweep', 'centaur_1', '--set', 'bodies.99.mass=1'],
    ['sweep', 'centaur_1', '--set', 'bodies.x.mass=1'],
    ['sweep', 'centaur_1', '--set', 'version.x=1'],
    ['sweep', 'centaur_1', '--set', 'bodies.-1.mass=5'],
    ['sweep', 'centaur_1', '--set', 'name=' + 'n' * 2000],
    ['replay', 'LOG', '--rate', '1e-300'],
    ['export', 'LOG', '--csv', '/proc/refuel_csv'],
])
@pytest.mark.process
def test_more_bad_arguments_are_one_short_line(tmp_path, argv):
    """Found by the second review: long names, sweep paths, replay rates, CSV targets."""
    if 'LOG' in argv:
        log = tmp_path / 'log'
        assert subprocess.run([sys.executable, '-m', 'refuel_ros', 'simulate', 'trmm_100',
                               '--duration', '5', '--out', str(log)],
                              capture_output=True).returncode == 0
        argv = [str(log) if a == 'LOG' else a for a in argv]
    if argv[0] == 'sweep':
        argv = argv + ['--duration', '1', '--out', str(tmp_path / 'sweep')]
    proc = subprocess.run([sys.executable, '-m', 'refuel_ros', *argv], capture_output=True,
                          text=True, timeout=BOUND_S)
    out = proc.stdout + proc.stderr
    lines = [line for line in out.splitlines() if 'error' in line.lower() or 'FATAL' in line]
    assert proc.returncode == 2 and 'Traceback' not in out, out[:500]
    assert len(lines) == 1 and len(lines[0]) < 400, out[:500]


def test_too_many_bodies_are_refused(tmp_path):
    def many(d):
        body = d['bodies'][0]
        d['bodies'] += [dict(body, name=f'extra{i}') for i in range(100)]
    path = tmp_path / 'many.yaml'
    path.write_text(_edited(many))
    with pytest.raises(Exception, match=r'bodies: at most 64 entries, got 102'):
        load_scenario(str(path))
