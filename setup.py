"""ament_python package: `colcon build` and `pip install .` both work (see README)."""
import atexit
import shutil
import tempfile
from glob import glob

from setuptools import find_packages, setup

package_name = 'refuel_ros'

# pip builds in the source tree, which then kept a build/ and a refuel_ros.egg-info/: default
# both to a scratch directory instead (colcon passes its own --build-base and --egg-base on
# the command line, which win over these defaults).
_scratch = tempfile.mkdtemp(prefix='refuel_ros-build-')
atexit.register(shutil.rmtree, _scratch, ignore_errors=True)

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.json')),
        ('share/' + package_name + '/config/scenarios', glob('config/scenarios/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        # the reference the executables' --help points at (docs/node.md, docs/logs.md, ...)
        ('share/' + package_name + '/docs', glob('docs/*.md')),
        # Executable shims so that `ros2 run` finds them after a plain `pip install .`
        # (pip ignores setup.cfg's install_scripts; colcon honours it).
        ('lib/' + package_name, glob('scripts/*')),
    ],
    # ROS packages (rclpy, *_msgs) are deliberately absent: on a ROS 2 machine they come
    # from the distribution; elsewhere requirements-ros.txt pins the PyPI wheels.
    install_requires=['setuptools', 'numpy>=1.24', 'scipy>=1.10', 'PyYAML>=6',
                      'mcap>=1.1', 'zstandard', 'rosbags>=0.10'],
    extras_require={'plot': ['matplotlib>=3.6'], 'dask': ['dask[distributed]>=2024.1']},
    python_requires='>=3.10',
    zip_safe=True,
    maintainer='refuel_ros developers',
    maintainer_email='refuel-ros@example.com',
    description='Docked-spacecraft attitude dynamics during propellant transfer, for ROS 2.',
    license='Apache-2.0',
    tests_require=['pytest'],
    options={'build': {'build_base': _scratch}, 'egg_info': {'egg_base': _scratch}},
    entry_points={
        'console_scripts': [
            'refuel = refuel_ros.startup:refuel',
            'sim_node = refuel_ros.ros.entry:sim_node',
            'recorder_node = refuel_ros.ros.entry:recorder_node',
            'replay_node = refuel_ros.ros.entry:replay_node',
            'pd_controller = refuel_ros.ros.entry:pd_controller',
        ],
    },
)
