"""Simulator + controller + recorder:
    ros2 launch rrp3_sim experiment.launch.py controller:=joint_pd_gravity \
        [params_file:=F] [mode:=lockstep] [q_desired:=[...]] [x_desired:=[...]] \
        [use_sim_time:=true] [bag:=DIR] [overwrite:=true] [record:=true] [rviz:=false]
        [view:=false] [view_port:=N] [namespace:=/arm1]

Arguments:
  controller    the control law (controller --help lists them)
  params_file   a params file with sections simulator, controller and recorder
                (or /** for all); default: config/experiment_launch.yaml
  mode          the simulator's mode, realtime or lockstep; empty = the params file's
  q_desired     joint-space target of a joint law, e.g. [0.8,-0.05,0.6]; empty = the params file's
  x_desired     end-effector target of a task law, e.g. [0.3,-0.35,0.25]; empty = the params file's
  use_sim_time  the controller and recorder follow /clock (default true)
  bag           the recorder's output directory; empty = the params file's (default
                rrp3_<date>_<time>)
  overwrite     the recorder replaces an existing bag; empty = the params file's (default
                false: an existing bag is refused, and the launch ends)
  record        start the recorder (default true)
  rviz          also start robot_state_publisher and RViz with the URDF (default false):
                the simulated robot's (sim.launch.py); a .urdf robot also goes to the
                simulator and the controller as robot_description
  view          also start the viewer, a Foxglove WebSocket server (default false;
                README, "Live view")
  view_port     the viewer's port; empty (default) = its default, 8765
  namespace     the namespace of every node, e.g. /arm1: their topics move under it
                (/arm1/joint_states, /arm1/clock, ...), so that two launches with two
                namespaces run two arms side by side (README, "Namespaces"); empty (default) = none

The simulator's and the controller's expected_subscribers (README, "Lockstep
protocol") are set from what the launch starts: the controller, the simulator
and, with record:=true, the recorder; they replace the params file's.
The launch ends when any of its nodes exits: the simulator at its end_time
(exit status 0), or a node that fails, e.g. controller:=bogus, or a recorder
refusing an existing bag (ros2 launch then exits 1, naming the node and its
exit code; the simulator exits 3 when its integration diverged).
For the report's scenarios with analysis, use `ros2 run rrp3_sim experiment`.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, IncludeLaunchDescription, OpaqueFunction
from launch.launch_description_sources import PythonLaunchDescriptionSource
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from rrp3_sim.launch_args import (REQUIRED, exit_handler, expected_subscribers, flag,
                                  given_parameters, namespace, robot_parameters,
                                  urdf_parameters)

ARGUMENTS = (
    ('controller', 'joint_pd_gravity', 'The control law (controller --help lists them).'),
    ('params_file', None, 'Parameters of the nodes: sections simulator, controller, recorder '
     '(or /** for all).'),
    ('mode', '', 'The simulator\'s mode, realtime or lockstep; empty = the params file\'s.'),
    ('q_desired', '', 'Joint-space target of a joint law, e.g. [0.8,-0.05,0.6]; '
     'empty = the params file\'s.'),
    ('x_desired', '', 'End-effector target [m, base_link] of a task law, e.g. [0.3,-0.35,0.25]; '
     'empty = the params file\'s.'),
    ('use_sim_time', 'true', 'The controller and the recorder follow /clock.'),
    ('bag', '', 'The recorder\'s output directory; empty = the params file\'s '
     '(default rrp3_<date>_<time>).'),
    ('overwrite', '', 'The recorder replaces an existing bag; empty = the params file\'s '
     '(default false: an existing bag is refused, and the launch ends).'),
    ('record', 'true', 'Start the recorder.'),
    ('rviz', 'false', 'Also start robot_state_publisher and RViz with the URDF (both must be '
     'installed; checked before anything starts).'),
    ('view', 'false', 'Also start the viewer, a Foxglove WebSocket server (README, "Live view").'),
    ('view_port', '', 'The viewer\'s port; empty = its default (8765).'),
    ('namespace', '', 'The namespace of every node, e.g. /arm1 (their topics move under it); '
     'empty = none.'),
)


def _nodes(context):
    args = {n: LaunchConfiguration(n).perform(context) for n, _, _ in ARGUMENTS}
    params_file = args['params_file']
    use_sim_time = flag('use_sim_time', args['use_sim_time'])
    record = flag('record', args['record'])
    expected = expected_subscribers(record, use_sim_time)
    ns = namespace(args['namespace'])      # None: no namespace of its own
    share = FindPackageShare('rrp3_sim')
    # The controller's model: its own section's robot, else the simulated one
    # (sim.launch.py); a URDF also as robot_description, as ros2_control takes it.
    robot = robot_parameters(params_file, 'controller')
    controller = Node(package='rrp3_controllers', executable='controller', name='controller',
                      output='screen', namespace=ns, parameters=[
                          params_file, urdf_parameters(robot), {'controller': args['controller'],
                                        'use_sim_time': use_sim_time,
                                        'expected_subscribers': expected['controller']},
                          given_parameters(args, ['q_desired', 'x_desired'])])
    nodes = [
        # The simulator first (it checks rviz:=true before anything starts);
        # its exit ends the launch (sim.launch.py), as any node's failure does.
        IncludeLaunchDescription(
            PythonLaunchDescriptionSource(PathJoinSubstitution([share, 'launch', 'sim.launch.py'])),
            launch_arguments={'params_file': params_file, 'mode': args['mode'],
                              'rviz': args['rviz'], 'view': args['view'],
                              'view_port': args['view_port'], 'namespace': ns or '',
                              'expected_subscribers': str(expected['simulator'])}.items()),
        controller, exit_handler(controller, 'controller', REQUIRED)]
    if record:
        recorder = Node(package='rrp3_sim', executable='recorder', name='recorder',
                        output='screen', namespace=ns, parameters=[
                            params_file, {'use_sim_time': use_sim_time},
                            given_parameters(args, ['bag', 'overwrite'])])
        nodes += [recorder, exit_handler(recorder, 'recorder', REQUIRED)]
    return nodes


def generate_launch_description():
    share = FindPackageShare('rrp3_sim')
    defaults = {'params_file': PathJoinSubstitution([share, 'config', 'experiment_launch.yaml'])}
    return LaunchDescription([
        *[DeclareLaunchArgument(n, default_value=defaults.get(n, d), description=desc)
          for n, d, desc in ARGUMENTS],
        OpaqueFunction(function=_nodes),
    ])
