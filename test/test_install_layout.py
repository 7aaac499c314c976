"""Both install paths put sim_node where `ros2 run refuel_ros sim_node` looks for it."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip('rclpy')
pytestmark = pytest.mark.ros

SOURCE = Path(__file__).resolve().parents[1]
TOP_LEVEL_SKIP = {'.venv', '.git', 'build', 'install', 'log', 'runs', '.pytest_cache'}


def _skip(directory, names):
    top = Path(directory) == SOURCE  # colcon's log/ at the top, not refuel_ros/log/
    return {n for n in names if (top and n in TOP_LEVEL_SKIP) or n == '__pycache__'
            or n.endswith('.egg-info')}


SITE = f'lib/python{sys.version_info.major}.{sys.version_info.minor}/site-packages'


def _copy_source(tmp_path):
    """Build from a copy, so builds never write into (or race on) the checkout."""
    src = tmp_path / 'src' / 'refuel_ros'
    shutil.copytree(SOURCE, src, ignore=_skip)
    return src


def _run_node(exe, prefix, ros_domain):
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain),
               PYTHONPATH=str(prefix / SITE),
               AMENT_PREFIX_PATH=os.pathsep.join([str(prefix), sys.prefix]),
               PATH=os.pathsep.join([os.path.dirname(sys.executable), os.environ['PATH']]))
    proc = subprocess.run([str(exe), '--ros-args', '-p', 'duration_s:=0.5',
                           '-p', 'real_time_factor:=0.0'], env=env, capture_output=True,
                          text=True, timeout=60, cwd=prefix)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'duration 0.5 s reached' in proc.stderr
    where = subprocess.run([sys.executable, '-c', 'import refuel_ros; print(refuel_ros.__file__)'],
                           env=env, capture_output=True, text=True, timeout=60,
                           cwd=prefix).stdout
    assert where.startswith(str(prefix)), where  # it ran the installed copy, not the checkout


def _assert_ament_layout(prefix):
    assert (prefix / 'share/ament_index/resource_index/packages/refuel_ros').is_file()
    assert (prefix / 'share/refuel_ros/package.xml').is_file()
    assert (prefix / 'share/refuel_ros/config/sim_node.yaml').is_file()
    assert (prefix / 'share/refuel_ros/config/scenarios/trmm_100.yaml').is_file()
    assert (prefix / 'share/refuel_ros/docs/node.md').is_file()  # what --help cites
    exe = prefix / 'lib/refuel_ros/sim_node'
    assert exe.is_file() and os.access(exe, os.X_OK)
    return exe


def test_colcon_build_installs_executable_in_lib_package(tmp_path, ros_domain):
    pytest.importorskip('colcon_core')
    src = _copy_source(tmp_path)
    colcon = Path(sys.executable).parent / 'colcon'
    proc = subprocess.run([str(colcon), '--log-base', str(tmp_path / 'log'), 'build',
                           '--base-paths', str(src.parent), '--build-base',
                           str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install')],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    prefix = tmp_path / 'install' / 'refuel_ros'
    exe = _assert_ament_layout(prefix)
    from ament_index_python.packages import get_package_prefix
    os.environ['AMENT_PREFIX_PATH'], saved = str(prefix), os.environ.get('AMENT_PREFIX_PATH', '')
    try:  # what `ros2 run` does: package prefix from the ament index, then lib/<package>/
        assert Path(get_package_prefix('refuel_ros')) == prefix
    finally:
        os.environ['AMENT_PREFIX_PATH'] = saved
    _run_node(exe, prefix, ros_domain)


def test_pip_install_places_shim_and_share_data(tmp_path, ros_domain):
    src = _copy_source(tmp_path)
    prefix = tmp_path / 'prefix'
    proc = subprocess.run([sys.executable, '-m', 'pip', 'install', '--quiet', '--no-deps',
                           '--no-build-isolation', '--disable-pip-version-check',
                           '--ignore-installed',
                           '--prefix', str(prefix), str(src)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (prefix / 'bin/sim_node').is_file()  # the console script, on PATH in a venv
    _run_node(_assert_ament_layout(prefix), prefix, ros_domain)


DEBIAN_12_PIP = '23.0.1'  # what `python3 -m venv` gives on Debian 12 (python3-pip-whl)


@pytest.mark.process
def test_the_pip_of_debian_12_builds_a_wheel_with_console_scripts_in_bin(tmp_path, ros_domain):
    """Issue 25: without a pyproject.toml, pip 23.0.1 (no `wheel` in a fresh venv) ran the
    legacy `setup.py install`, and setup.cfg's install_scripts (colcon's layout) sent the
    console scripts to lib/refuel_ros/ over the shims: `sim_node: command not found`. With
    pyproject.toml it builds a wheel in isolation (setuptools and wheel from the index), as
    the README's recipe then does."""
    venv = tmp_path / 'venv'
    subprocess.run([sys.executable, '-m', 'venv', str(venv)], check=True, timeout=120)
    pip = [str(venv / 'bin/python'), '-m', 'pip', '--disable-pip-version-check']
    proc = subprocess.run(pip + ['install', '--quiet', f'pip=={DEBIAN_12_PIP}'],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    version = subprocess.run(pip + ['--version'], capture_output=True, text=True, timeout=60)
    assert version.stdout.startswith(f'pip {DEBIAN_12_PIP} ')
    subprocess.run(pip + ['uninstall', '--quiet', '--yes', 'wheel'], capture_output=True,
                   timeout=60)  # as in a fresh Debian venv: the legacy path needs it absent
    proc = subprocess.run(pip + ['install', '--no-deps', str(_copy_source(tmp_path))],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "legacy 'setup.py install'" not in proc.stdout + proc.stderr
    for name in ('refuel', 'sim_node', 'recorder_node', 'replay_node', 'pd_controller'):
        assert (venv / 'bin' / name).is_file(), name  # the console scripts, on PATH
    for shim in (SOURCE / 'scripts').iterdir():  # what ros2 run finds, not a console script
        assert (venv / 'lib/refuel_ros' / shim.name).read_text() == shim.read_text()
    _assert_ament_layout(venv)


def test_pip_install_does_not_pull_ros_wheels():
    setup = (SOURCE / 'setup.py').read_text()
    requires = setup[setup.index('install_requires'):setup.index('extras_require')]
    assert 'ros-' not in requires and 'rclpy' not in requires
