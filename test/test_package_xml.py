"""package.xml declares every runtime dependency that has a rosdep key, each key one that
ros/rosdistro holds (test/data/rosdep_keys.txt: the keys as found there, with the commit), and
the ones without a key are said to the user (README, refuel_ros/dependencies.py)."""
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from refuel_ros.dependencies import INSTALL

ROOT = Path(__file__).resolve().parents[1]
# setup.py's install_requires -> the rosdep key it has (None: none in rosdistro)
KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'PyYAML': 'python3-yaml',
        'rosbags': 'python3-rosbags-pip', 'mcap': None, 'zstandard': None,
        'setuptools': 'build'}  # setuptools: what builds the package, not a runtime import


def _depends(kind):
    return [e.text for e in ET.parse(ROOT / 'package.xml').getroot().iter(kind)]


def _rosdistro_keys():
    lines = (ROOT / 'test/data/rosdep_keys.txt').read_text().splitlines()
    return {line.split()[0] for line in lines if line and not line.startswith('#')}


def _install_requires():
    text = (ROOT / 'setup.py').read_text()
    block = text[text.index('install_requires'):text.index('extras_require')]
    return [re.split(r'[<>=\[]', r)[0] for r in re.findall(r"'([^']+)'", block)]


def test_every_python_key_is_one_rosdistro_holds():
    declared = [k for k in _depends('exec_depend') + _depends('test_depend')
                if k.startswith('python3-')]
    assert declared and set(declared) <= _rosdistro_keys()


def test_every_runtime_requirement_is_a_declared_key_or_said_to_have_none():
    execs = set(_depends('exec_depend'))
    for requirement in _install_requires():
        assert requirement in KEYS, f'{requirement}: which rosdep key?'
        key = KEYS[requirement]
        if key is None:  # no key: dependencies.py's line and the README say how to install it
            assert 'no rosdep key' in INSTALL[requirement]
            assert requirement in (ROOT / 'README.md').read_text()
        elif key != 'build':
            assert key in execs, requirement
    assert 'python3-matplotlib' in execs  # refuel plot is part of the package


def test_the_readme_gives_the_standard_colcon_path():
    readme = (ROOT / 'README.md').read_text()
    assert 'rosdep install --from-paths src --ignore-src -y' in readme
    assert readme.index('rosdep install') < readme.index('colcon build')
