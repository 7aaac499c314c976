"""Start sim_node with its installed parameter file (ROS 2 installs; launch is not on PyPI).

    ros2 launch refuel_ros sim.launch.py scenario:=trmm_100 real_time_factor:=10.0
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    params = os.path.join(get_package_share_directory('refuel_ros'), 'config', 'sim_node.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('scenario', default_value='oe_astro_nextsat'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0'),
        Node(package='refuel_ros', executable='sim_node', name='sim_node', output='screen',
             parameters=[params, {'scenario': LaunchConfiguration('scenario'),
                                  'real_time_factor': LaunchConfiguration('real_time_factor')}]),
    ])
