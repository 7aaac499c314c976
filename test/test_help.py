"""--help on every executable: usage, every parameter and the topics, exit 0, no ROS start."""
import importlib
import os
import subprocess
import sys

import pytest

NODES = ('sim_node', 'recorder_node', 'replay_node', 'pd_controller')
BIN = os.path.dirname(sys.executable)


@pytest.mark.process
@pytest.mark.parametrize('name', NODES)
@pytest.mark.parametrize('flag', ['--help', '-h'])
def test_help_prints_usage_parameters_and_topics(name, flag):
    pytest.importorskip('rclpy')
    exe = os.path.join(BIN, name)
    if not os.path.exists(exe):
        pytest.skip(f'{name} console script not installed')
    out = subprocess.run([exe, flag], capture_output=True, text=True, timeout=60,
                         stdin=subprocess.DEVNULL)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ''  # nothing from rcl: no context was started
    module = importlib.import_module(f'refuel_ros.ros.{name}')
    assert f'usage: ros2 run refuel_ros {name}' in out.stdout
    for parameter in module.PARAMETERS:
        assert f'\n  {parameter} ' in out.stdout, parameter
    for topic, _, _, _ in module.TOPICS:
        assert topic in out.stdout


@pytest.mark.process
def test_refuel_help_lists_its_commands():
    out = subprocess.run([os.path.join(BIN, 'refuel'), '--help'], capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0
    for command in ('simulate', 'record', 'replay', 'resim', 'plot', 'compare', 'sweep'):
        assert command in out.stdout


def test_help_anywhere_but_as_a_value():
    from refuel_ros.ros.usage import wants_help
    assert wants_help(['sim_node', '--help'])
    assert wants_help(['sim_node', '--ros-args', '--help'])  # rcl would refuse it anyway
    assert wants_help(['sim_node', '--ros-args', '-p', 'rate_hz:=50', '--', '--help'])
    assert not wants_help(['sim_node', '--ros-args', '-p', '--help'])
    assert not wants_help(['sim_node', '--ros-args', '-r', '--help'])


@pytest.mark.parametrize('argv, status, text', [
    (['--version'], 0, 'sim_node (refuel_ros) '),
    (['--helpx'], 2, "unknown argument '--helpx'"),
    (['rate_hz:=50'], 2, 'parameters go after --ros-args'),
])
@pytest.mark.process
def test_own_arguments_other_than_help(argv, status, text):
    pytest.importorskip('rclpy')
    out = subprocess.run([os.path.join(BIN, 'sim_node'), *argv], capture_output=True,
                         text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert out.returncode == status and text in out.stdout + out.stderr
    assert 'Traceback' not in out.stderr


@pytest.mark.ros
def test_pd_controller_says_its_gains_and_what_it_holds_at_start(ros_domain):
    import signal

    from test_recorder_complete import Process
    pytest.importorskip('rclpy')
    controller = Process(ros_domain, 'pd_controller', '-p', 'kp:=3', '-p', 'kd:=150',
                         '-p', 'hold_initial:=false', '-p', 'target_xyzw:=[0.0, 0.0, 1.0, 0.0]')
    try:
        controller.wait_for('PD attitude control: kp 3 N·m/rad, kd 150 N·m·s/rad')
        controller.wait_for('holding target_xyzw: q(stack w.r.t. eci) x y z w = 0.000000 '
                            '0.000000 1.000000 0.000000')
    finally:
        assert controller.stop(signal.SIGINT) == 0


@pytest.mark.parametrize('name', NODES)
def test_help_cites_only_docs_the_package_ships(name):
    """A --help that points at a file points at one a user has: docs/*.md, which setup.py
    installs to share/refuel_ros/docs (the source study's DESIGN.md, PHYSICS.md and ROS2.md
    are not shipped)."""
    import re
    from pathlib import Path
    pytest.importorskip('rclpy')
    from refuel_ros.ros.usage import usage
    root = Path(__file__).resolve().parents[1]
    text = usage(importlib.import_module(f'refuel_ros.ros.{name}'), name)
    cited = re.findall(r'[\w./-]+\.md\b', text)
    assert "glob('docs/*.md')" in (root / 'setup.py').read_text()
    for path in cited:
        assert path.startswith('docs/') and (root / path).is_file(), path


def _blocking(tmp_path, package):
    """A directory that, first on PYTHONPATH, makes `import package` fail as a missing one."""
    (tmp_path / package).mkdir()
    (tmp_path / package / '__init__.py').write_text(
        f'raise ModuleNotFoundError("No module named {package!r}", name={package!r})\n')
    return dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(tmp_path)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))


@pytest.mark.process
@pytest.mark.parametrize('exe, args, package', [
    ('sim_node', ['--help'], 'mcap'), ('sim_node', ['--help'], 'scipy'),
    ('recorder_node', ['--help'], 'zstandard'), ('refuel', ['scenarios'], 'yaml'),
    ('refuel', ['plot', 'no-such-log'], 'matplotlib')])
def test_a_missing_package_is_one_line_saying_how_to_install_it(tmp_path, exe, args, package):
    """Issue 25: after colcon build without pip, `sim_node --help` was a traceback at
    ModuleNotFoundError (scipy, then mcap); a plot without matplotlib too."""
    pytest.importorskip('rclpy')
    if package == 'matplotlib':  # plot reads the log first: give it one
        from refuel_ros.log import write_trajectory
        from refuel_ros.scenario import load_scenario
        from refuel_ros.simulation import Simulator
        scenario = load_scenario('trmm_100')
        args = ['plot', str(tmp_path / 'log')]
        write_trajectory(tmp_path / 'log', Simulator(scenario).advance(5.0, 1.0), scenario)
    out = subprocess.run([os.path.join(BIN, exe), *args], capture_output=True, text=True,
                         timeout=60, stdin=subprocess.DEVNULL, env=_blocking(tmp_path, package))
    assert out.returncode != 0
    assert 'Traceback' not in out.stderr and out.stdout == ''
    assert out.stderr.strip().splitlines() == [
        f'{exe}: the Python package {package!r} is not installed: ' + __import__(
            'refuel_ros.dependencies', fromlist=['INSTALL']).INSTALL[package]]
