"""Code style: flake8 at the ament line length (99), as ament_flake8 would run it."""
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.linter


@pytest.mark.process
def test_flake8_clean():
    pytest.importorskip('flake8')
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, '-m', 'flake8', '--max-line-length', '99',
                           'refuel_ros', 'test', 'bench', 'launch', 'setup.py'],
                          cwd=root, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
