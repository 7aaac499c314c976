"""Every `sh` block of README.md and docs/*.md, run as written but shortened (durations cut;
`make test`, which is this suite, left out), in a fresh directory with a fresh environment:
no inherited ROS or AMENT variables, a ROS domain of its own. A README command without a rule
here fails the test, so a new command cannot go untried."""
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from processes import LineReader

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros
SOURCE = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)

# (pattern of a README command, replacement: the shortened command; None: not run, why)
RULES = [
    (r'^make test\b.*', None),  # this suite itself
    (r'^make run\b.*', 'make run ROS_ARGS="-p duration_s:=1 -p real_time_factor:=0"'),
    (r'^python3 -m venv /tmp/refuel-venv && \. /tmp/refuel-venv/bin/activate$',
     'python3 -m venv {tmp}/refuel-venv && . {tmp}/refuel-venv/bin/activate'),
    (r'^pip install -r requirements-ros.txt \.$', r'\g<0>'),
    (r'^export AMENT_PREFIX_PATH=.*$', r'\g<0>'),
    (r'^sim_node --help$', r'\g<0>'),
    (r'^\.venv/bin/refuel (scenarios|info .*|resim .*|plot .*|compare .*|export .*|'
     r'replay .*|log repair .*|scenario (check|schema) .*)$', r'\g<0>'),
    (r'^(\.venv/bin/refuel simulate trmm_100(_arrays)? --out .*)$', r'\1 --duration 200'),
    (r'^\.venv/bin/refuel layout .*$', r'\g<0>'),
    # docs/viewer.md's screenshots: npm and a viewer's web build, outside the suite
    (r'^cd tools/viewer && npm install$', None),
    (r'^node screenshots\.mjs .*$', None),
    (r'^(\.venv/bin/refuel simulate .*)--duration 600(.*)$', r'\1--duration 3\2'),
    (r'^(\.venv/bin/refuel sweep .*)$', r'\1 --duration 20'),
    (r'^(\.venv/bin/sim_node --ros-args .*)duration_s:=600$', r'\1duration_s:=3'),
    (r'^\.venv/bin/refuel record .*$', 'background'),  # until the next command is done
    (r'^\.venv/bin/pd_controller --ros-args .* &$', r'\g<0>'),
    (r'^(\.venv/bin/sim_node --ros-args .*lockstep:=true.*)duration_s:=60\.0$',
     r'\1duration_s:=3.0'),
    (r'^kill \$!$', r'\g<0>'),
    (r'^make study\b.*', None),  # minutes; test_study_report.py runs its reduced version
    (r'^mkdir -p runs$', r'\g<0>'),
    (r'^\.venv/bin/dask (scheduler|worker) .* &$', r'\g<0>'),
    (r'^kill %[12] && wait %[12] \|\| true$', r'\g<0>'),
]


def _blocks():
    text = ''.join(p.read_text() for p in [SOURCE / 'README.md',
                                           *sorted((SOURCE / 'docs').glob('*.md'))])
    return [[line.split('  #')[0].strip() for line in block.splitlines()
             if line.strip() and not line.startswith('#')]
            for block in re.findall(r'^```sh\n(.*?)^```', text, re.S | re.M)]


def _shorten(command, tmp):
    for pattern, replacement in RULES:
        if re.match(pattern, command):
            if replacement in (None, 'background'):
                return replacement
            return re.sub(pattern, replacement, command).replace('{tmp}', str(tmp))
    raise AssertionError(f'README command without a rule in {__file__}: {command!r}')


@pytest.fixture
def fresh(tmp_path, ros_domain):
    """A copy of the checkout (its files in git, as a clone has them) with this venv."""
    work = tmp_path / 'checkout'
    files = subprocess.run(['git', 'ls-files', '-z'], cwd=SOURCE, capture_output=True,
                           check=True).stdout.decode().split('\0')
    for name in filter(None, files):
        (work / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(SOURCE / name, work / name)
    (work / '.venv').symlink_to(VENV)
    env = {'PATH': os.environ['PATH'], 'HOME': str(tmp_path), 'LANG': 'C.UTF-8',
           'ROS_DOMAIN_ID': str(ros_domain), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST',
           'PIP_DISABLE_PIP_VERSION_CHECK': '1', 'MPLBACKEND': 'Agg'}
    for key in ('PIP_FIND_LINKS', 'PIP_INDEX_URL', 'PIP_EXTRA_INDEX_URL', 'PIP_CERT',
                'SSL_CERT_FILE', 'PIP_DEFAULT_TIMEOUT'):
        if key in os.environ:
            env[key] = os.environ[key]
    return work, env, tmp_path


@pytest.mark.parametrize('index', range(len(_blocks())))
def test_readme_block_runs(index, fresh):
    work, env, tmp = fresh
    if any(line.startswith('make ') for line in _blocks()[index]):
        # make's stamp must not look older than the copied files: nothing to rebuild
        os.utime(VENV / '.installed')
    script, background = [], None
    commands = [_shorten(c, tmp) for c in _blocks()[index]]
    for command in commands:
        if command is None:
            continue
        if command == 'background':
            background = len(script)
            continue
        script.append(command)
    if background is None:
        _run('set -e\n' + '\n'.join(script), work, env)
    else:  # the recorder runs while the commands after it do, then gets Ctrl-C
        _run('set -e\n' + '\n'.join(script[:background]), work, env)
        record = next(c for c in _blocks()[index] if c.startswith('.venv/bin/refuel record'))
        proc = subprocess.Popen(['bash', '-c', f'exec {record}'], cwd=work, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True)
        try:
            LineReader(proc).wait_for('recording to')
            _run('set -e\n' + script[background], work, env)  # the replay, recorded
        finally:
            os.killpg(proc.pid, signal.SIGINT)
            out, _ = proc.communicate(timeout=60)
        assert proc.returncode == 0, out
        _run('set -e\n' + '\n'.join(script[background + 1:]), work, env)
    if any(c.startswith('pip install -r requirements-ros.txt') for c in _blocks()[index]):
        # the pip recipe: what `ros2 run` then finds (ros2run's lookup)
        _ros2_run(work, env, tmp / 'refuel-venv')
    assert not [p.name for p in work.iterdir() if p.name == 'build' or
                p.name.endswith('.egg-info')]


def _run(script, work, env):
    proc = subprocess.run(['bash', '-c', script], cwd=work, env=env, capture_output=True,
                          text=True, timeout=900, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, f'{script}\n--- stdout\n{proc.stdout}\n--- stderr\n' \
                                 f'{proc.stderr}'
    assert 'Traceback' not in proc.stdout + proc.stderr, script
    return proc


def _ros2_run(work, env, venv):
    """ros2run.api.get_executable_path: the package prefix from the ament index
    (AMENT_PREFIX_PATH), then <prefix>/lib/<package>/<executable>, run with the venv first
    on PATH, as the recipe sets them."""
    env = dict(env, AMENT_PREFIX_PATH=str(venv), PATH=f'{venv}/bin:{env["PATH"]}')
    lookup = ('from ament_index_python.packages import get_package_prefix; '
              'print(get_package_prefix("refuel_ros"))')
    prefix = subprocess.run([f'{venv}/bin/python', '-c', lookup], env=env, cwd=work,
                            capture_output=True, text=True, check=True).stdout.strip()
    assert Path(prefix) == venv
    exe = Path(prefix) / 'lib' / 'refuel_ros' / 'sim_node'
    assert os.access(exe, os.X_OK)
    proc = subprocess.run([str(exe), '--ros-args', '-p', 'duration_s:=1',
                           '-p', 'real_time_factor:=0'], env=env, cwd=work,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and 'duration 1 s reached' in proc.stderr, proc.stderr
