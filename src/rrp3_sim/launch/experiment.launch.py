"""Simulator + controller + recorder:
    ros2 launch rrp3_sim experiment.launch.py controller:=joint_pd_gravity \
        [params_file:=F] [use_sim_time:=true] [bag:=DIR] [record:=true] [rviz:=false]

Arguments:
  controller    the control law (controller --help lists them)
  params_file   a params file with sections for the simulator, controller and
                recorder nodes (or /** for all); default: the packaged defaults
  use_sim_time  the controller and recorder follow /clock (default true)
  bag           the recorder's output directory (default rrp3_<date>_<time>)
  record        start the recorder (default true)
  rviz          also start robot_state_publisher and RViz with the URDF

For the report's scenarios with analysis, use `ros2 run rrp3_sim experiment`.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription
from launch.conditions import IfCondition
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    controller = LaunchConfiguration('controller')
    params_file = LaunchConfiguration('params_file')
    use_sim_time = LaunchConfiguration('use_sim_time')
    share = FindPackageShare('rrp3_sim')
    return LaunchDescription([
        DeclareLaunchArgument('controller', default_value='joint_pd_gravity',
                              description='The control law.'),
        DeclareLaunchArgument('params_file', default_value=PathJoinSubstitution(
            [share, 'config', 'experiment_launch.yaml']),
            description='Parameters of the nodes (sections simulator, controller, recorder).'),
        DeclareLaunchArgument('use_sim_time', default_value='true'),
        DeclareLaunchArgument('bag', default_value=''),
        DeclareLaunchArgument('record', default_value='true'),
        DeclareLaunchArgument('rviz', default_value='false'),
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution([share, 'launch', 'sim.launch.py'])),
            launch_arguments={'params_file': params_file,
                              'rviz': LaunchConfiguration('rviz')}.items()),
        Node(package='rrp3_controllers', executable='controller', name='controller',
             parameters=[params_file, {'controller': controller, 'use_sim_time': use_sim_time}],
             output='screen'),
        Node(package='rrp3_sim', executable='recorder', name='recorder',
             parameters=[{'bag': LaunchConfiguration('bag'), 'use_sim_time': use_sim_time}],
             condition=IfCondition(LaunchConfiguration('record')), output='screen'),
    ])
