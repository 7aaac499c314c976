"""A missing third-party package said in one line with how to install it (not a
traceback), for `refuel` (startup.py, cli.py) and for the nodes (ros/entry.py).

package.xml declares every runtime dependency that has a rosdep key (`rosdep install` brings
them after a colcon checkout); mcap and zstandard have none in ros/rosdistro, so on that path
they come from pip. This table is the one place that says so to a user.
"""
INSTALL = {
    'numpy': 'rosdep key python3-numpy, or pip install numpy',
    'scipy': 'rosdep key python3-scipy, or pip install scipy',
    'yaml': 'rosdep key python3-yaml, or pip install PyYAML',
    'rosbags': 'rosdep key python3-rosbags-pip, or pip install rosbags',
    'matplotlib': 'rosdep key python3-matplotlib, or pip install matplotlib (for plots)',
    'mcap': 'pip install mcap zstandard (no rosdep key)',
    'zstandard': 'pip install zstandard (no rosdep key)',
    'distributed': 'pip install "dask[distributed]" (for --scheduler)',
    'dask': 'pip install "dask[distributed]" (for --scheduler)',
    'rclpy': 'source a ROS 2 installation (setup.bash), or pip install -r requirements-ros.txt',
}


def missing(exc, program):
    """The one line for a ModuleNotFoundError of a package in INSTALL, else None."""
    name = (getattr(exc, 'name', None) or '').split('.')[0]
    if name not in INSTALL:
        return None
    return f'{program}: the Python package {name!r} is not installed: {INSTALL[name]}'
