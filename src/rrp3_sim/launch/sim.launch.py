"""The simulator alone:
    ros2 launch rrp3_sim sim.launch.py [params_file:=F] [mode:=lockstep] [rviz:=true] \
        [expected_subscribers:=[/joint_states=2]] [view:=true [view_port:=8765]] \
        [namespace:=/arm1]

Arguments:
  params_file  a simulator params file (default: none, the node's defaults;
               `simulator --print-params` prints them as a params file)
  mode         realtime or lockstep; empty (default) = the params file's
  expected_subscribers  the start guarantee's counts, a list of TOPIC=N
               (README, "Lockstep protocol"); empty (default) = the params file's
  rviz         also start robot_state_publisher with the URDF, and RViz
               (default false); checked before anything starts. The URDF is
               the simulated robot's (params_file's robot_description, or its
               robot_description_file: a .urdf's text, or the URDF generated
               from a robot YAML); a URDF is also the simulator's robot_description
  view         also start the viewer, a Foxglove WebSocket server (default false;
               README, "Live view"), showing the arm of params_file's
               robot_description_file
  view_port    the viewer's port; empty (default) = its default, 8765
  namespace    the namespace of every node, e.g. /arm1: their topics move under it
               (/arm1/joint_states, /arm1/clock, ...; README, "Interfaces");
               empty (default) = none (or an including launch's PushRosNamespace)

The launch ends when the simulator exits: at its end_time (exit status 0), or
when it fails (ros2 launch then exits 1; the simulator exits 3 when its
integration diverged, 2 for an invalid parameter). Any node's failure ends
it the same way; closing RViz or the viewer does not.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue

from rrp3_sim.launch_args import (CLOCK_REMAPPINGS, ENDS_RUN, OPTIONAL, check_rviz, exit_handler,
                                  flag, given_parameters, namespace, robot_parameters,
                                  robot_urdf, urdf_parameters, viewer_parameters)


def _nodes(context):
    args = {n: LaunchConfiguration(n).perform(context)
            for n in ('mode', 'rviz', 'expected_subscribers', 'view', 'view_port', 'namespace')}
    rviz = flag('rviz', args['rviz'])
    check_rviz(rviz)
    ns = namespace(args['namespace'])      # None: no namespace of its own
    params_file = LaunchConfiguration('params_file').perform(context)
    robot = robot_parameters(params_file)          # the simulated robot, for every node here
    urdf = urdf_parameters(robot)                  # its URDF text, when it is a URDF
    sim = Node(package='rrp3_sim', executable='simulator', name='simulator', output='screen',
               namespace=ns, parameters=[*([params_file] if params_file else []), urdf,
                           given_parameters(args, ['mode', 'expected_subscribers'])])
    # Its exit ends the launch, with exit status 1 when it failed (launch_args.exit_outcome).
    actions = [sim, exit_handler(sim, 'simulator', ENDS_RUN)]
    if flag('view', args['view']):
        viewer = Node(package='rrp3_sim', executable='viewer', name='viewer', output='screen',
                      namespace=ns,
                      parameters=[{**viewer_parameters(params_file, args['view_port']), **urdf}])
        actions += [viewer, exit_handler(viewer, 'viewer', OPTIONAL)]
    if rviz:
        # The same URDF as the nodes': robot_state_publisher's frames are the simulated arm's.
        robot_description = ParameterValue(robot_urdf(robot)[0], value_type=str)
        # Not the suite's: told to follow the clock of their namespace.
        rsp = Node(package='robot_state_publisher', executable='robot_state_publisher',
                   parameters=[{'robot_description': robot_description, 'use_sim_time': True}],
                   output='screen', namespace=ns, remappings=CLOCK_REMAPPINGS)
        rviz2 = Node(package='rviz2', executable='rviz2', output='screen', namespace=ns,
                     remappings=CLOCK_REMAPPINGS, parameters=[{'use_sim_time': True}])
        actions += [rsp, exit_handler(rsp, 'robot_state_publisher', OPTIONAL),
                    rviz2, exit_handler(rviz2, 'rviz2', OPTIONAL)]
    return actions


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument('params_file', default_value='',
                              description='Simulator parameters (a ROS 2 params file); empty = '
                              'the node\'s defaults.'),
        DeclareLaunchArgument('mode', default_value='',
                              description='realtime or lockstep; empty = the params file\'s.'),
        DeclareLaunchArgument('expected_subscribers', default_value='',
                              description='The start guarantee: a list of TOPIC=N, e.g. '
                              '[/joint_states=2]; empty = the params file\'s.'),
        DeclareLaunchArgument('rviz', default_value='false',
                              description='Also start robot_state_publisher with the URDF, and '
                              'RViz (both must be installed; checked before anything starts).'),
        DeclareLaunchArgument('view', default_value='false',
                              description='Also start the viewer, a Foxglove WebSocket server '
                              '(README, "Live view").'),
        DeclareLaunchArgument('view_port', default_value='',
                              description='The viewer\'s port; empty = its default (8765).'),
        DeclareLaunchArgument('namespace', default_value='',
                              description='The namespace of every node, e.g. /arm1 (their topics '
                              'move under it); empty = none.'),
        OpaqueFunction(function=_nodes),
    ])
