"""Start sim_node with its installed parameter file (ROS 2 installs; launch is not on PyPI).

    ros2 launch refuel_ros sim.launch.py scenario:=trmm_100 real_time_factor:=10
    ros2 launch refuel_ros sim.launch.py --show-args      # every argument, described

Launch arguments are strings; each is converted to its parameter's type here (ParameterValue
with value_type), so `real_time_factor:=10` arrives as the double 10.0 and `record:=` as an
empty string rather than whatever YAML would make of it.
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

# name: (default, parameter type or None for a launch-only argument, description)
ARGUMENTS = {
    'scenario': ('oe_astro_nextsat', str,
                 'built-in scenario name (ros2 run refuel_ros refuel scenarios) or a .yaml path'),
    'real_time_factor': ('1.0', float, 'sim seconds per wall second; 0 runs flat out'),
    'rate_hz': ('100.0', float, 'integration and output steps per sim second'),
    'lockstep': ('false', bool, 'wait for a control_torque stamped with each step'),
    'record': ('', str, 'log directory sim_node writes (rosbag2 MCAP); empty: none'),
    'namespace': ('', None, 'namespace of the node and its relative topics (refuel/*); '
                  '/clock and /diagnostics stay absolute'),
}


def generate_launch_description():
    params = os.path.join(get_package_share_directory('refuel_ros'), 'config', 'sim_node.yaml')
    overrides = {name: ParameterValue(LaunchConfiguration(name), value_type=kind)
                 for name, (_, kind, _) in ARGUMENTS.items() if kind is not None}
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, _, text) in ARGUMENTS.items()),
        Node(package='refuel_ros', executable='sim_node', name='sim_node', output='screen',
             namespace=LaunchConfiguration('namespace'), parameters=[params, overrides]),
    ])
