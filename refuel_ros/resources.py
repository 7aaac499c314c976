"""Where the package's data (config/, scenarios) lives, however it was installed.

Looked up in this order:
1. a source checkout (``pip install -e .`` or PYTHONPATH): ``<checkout>/config``;
2. the ament index (colcon install, or any prefix listed in AMENT_PREFIX_PATH);
3. ``sys.prefix/share/refuel_ros`` (a plain ``pip install .`` puts data_files there).
"""
import os
import sys
from pathlib import Path

PACKAGE = 'refuel_ros'


def _candidates():
    checkout = Path(__file__).resolve().parent.parent
    if (checkout / 'package.xml').is_file():
        yield checkout
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            yield Path(prefix) / 'share' / PACKAGE
    yield Path(sys.prefix) / 'share' / PACKAGE


def share_dir():
    """The directory holding ``config/`` and ``package.xml`` (a Path); raises if none exists."""
    for candidate in _candidates():
        if (candidate / 'config' / 'scenarios').is_dir():
            return candidate
    searched = ', '.join(str(c) for c in _candidates())
    raise FileNotFoundError(f'refuel_ros data not found (looked in {searched}); '
                            'reinstall the package or set AMENT_PREFIX_PATH')


def config_path(*parts):
    """Path of a file under the package's config/ directory."""
    return share_dir().joinpath('config', *parts)
