"""The simulator alone: ros2 launch rrp3_sim sim.launch.py [params_file:=F] [rviz:=true]

Arguments:
  params_file  a simulator params file (default: the packaged defaults)
  rviz         also start robot_state_publisher with the URDF (default false)
"""
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    params_file = LaunchConfiguration('params_file')
    rviz = LaunchConfiguration('rviz')
    urdf = os.path.join(get_package_share_directory('rrp3_description'), 'urdf', 'rrp3.urdf')
    with open(urdf, encoding='utf-8') as f:
        robot_description = ParameterValue(f.read(), value_type=str)
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value=PathJoinSubstitution(
            [FindPackageShare('rrp3_sim'), 'config', 'simulator.yaml']),
            description='Simulator parameters (ROS 2 params file).'),
        DeclareLaunchArgument('rviz', default_value='false',
                              description='Start robot_state_publisher (and RViz) with the URDF.'),
        Node(package='rrp3_sim', executable='simulator', name='simulator',
             parameters=[params_file], output='screen'),
        Node(package='robot_state_publisher', executable='robot_state_publisher',
             parameters=[{'robot_description': robot_description, 'use_sim_time': True}],
             condition=IfCondition(rviz), output='screen'),
        Node(package='rviz2', executable='rviz2', condition=IfCondition(rviz), output='screen',
             parameters=[{'use_sim_time': True}]),
    ])

