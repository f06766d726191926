"""Launch files: right for a real Jazzy, checked as far as this machine allows."""
import ast
import importlib.util
import re
from pathlib import Path

import pytest
from launchcheck import declared_arguments

PKG = Path(__file__).resolve().parents[1]
SRC = PKG.parent
LAUNCH = sorted((PKG / 'launch').glob('*.launch.py'))


def console_scripts(package: str) -> set:
    text = (SRC / package / 'setup.py').read_text()
    return set(re.findall(r"'([\w-]+) = [\w.]+:\w+'", text))


def node_calls(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', '') == 'Node':
            kw = {k.arg: k.value for k in node.keywords}
            yield kw['package'].value, kw['executable'].value


def test_launch_files_start_executables_that_exist():
    assert {p.name for p in LAUNCH} == {'sim.launch.py', 'experiment.launch.py'}
    seen = set()
    for path in LAUNCH:
        for package, exe in node_calls(path):
            seen.add((package, exe))
            if package.startswith('rrp3_'):
                assert exe in console_scripts(package), (path.name, package, exe)
    assert ('rrp3_sim', 'simulator') in seen and ('rrp3_controllers', 'controller') in seen
    assert ('rrp3_sim', 'recorder') in seen
    assert ('robot_state_publisher', 'robot_state_publisher') in seen


def test_every_launch_argument_is_described_and_documented():
    readme = (SRC.parent / 'README.md').read_text()
    experiment = declared_arguments(PKG / 'launch' / 'experiment.launch.py')
    assert {'controller', 'params_file', 'use_sim_time', 'rviz', 'bag', 'overwrite', 'record',
            'mode', 'q_desired', 'x_desired', 'view', 'view_port', 'namespace'} == set(experiment)
    sim = declared_arguments(PKG / 'launch' / 'sim.launch.py')
    assert {'params_file', 'mode', 'rviz', 'expected_subscribers', 'view', 'view_port',
            'namespace'} == set(sim)
    for path, args in (('experiment.launch.py', experiment), ('sim.launch.py', sim)):
        doc = ast.get_docstring(ast.parse((PKG / 'launch' / path).read_text()))
        for name, desc in args.items():
            assert len(desc) > 10, (path, name, 'has no description')
            assert f'  {name} ' in doc, (path, name, 'not in the file\'s docstring')
            assert f'{name}:=' in readme, (path, name, 'not in the README')


def test_launch_arguments_become_parameters_only_when_given():
    from rrp3_sim.launch_args import LaunchArgumentError, flag, given_parameters
    args = {'q_desired': '[0.8, -0.05, 0.6]', 'x_desired': '', 'mode': 'lockstep', 'bag': ' '}
    assert given_parameters(args, ['q_desired', 'x_desired', 'mode', 'bag']) == {
        'q_desired': [0.8, -0.05, 0.6], 'mode': 'lockstep'}
    with pytest.raises(LaunchArgumentError, match=r'q_desired:=\[0.8,: not a valid value'):
        given_parameters({'q_desired': '[0.8,'}, ['q_desired'])
    assert flag('rviz', 'True') and not flag('rviz', '0')
    with pytest.raises(LaunchArgumentError, match='rviz:=maybe: expected true or false'):
        flag('rviz', 'maybe')


@pytest.mark.parametrize('text, ns', [('', None), ('  ', None), ('/', None), ('arm1', '/arm1'),
                                      ('/arm1', '/arm1'), ('/robots/arm_2/', '/robots/arm_2')])
def test_the_namespace_argument_is_absolute_or_none(text, ns):
    from rrp3_sim.launch_args import namespace
    assert namespace(text) == ns


@pytest.mark.parametrize('text', ['/arm 1', '/1arm', '//arm1', '/arm1//x', 'arm-1', '~/arm'])
def test_an_invalid_namespace_argument_is_refused_with_its_reason(text):
    from rrp3_sim.launch_args import LaunchArgumentError, namespace
    with pytest.raises(LaunchArgumentError, match=f'namespace:={re.escape(text)}: not a ROS namespace'):
        namespace(text)


def test_the_launch_tells_other_nodes_to_follow_the_clock_of_their_namespace():
    from rrp3_ros import interfaces as itf
    from rrp3_sim.launch_args import CLOCK_REMAPPINGS
    # the rule the suite's nodes give themselves, as launch_ros takes remappings
    assert CLOCK_REMAPPINGS == [('/clock', 'clock')]
    assert itf.CLOCK_REMAP == ('--ros-args', '-r', '/clock:=clock')


def test_rviz_without_its_packages_is_refused_before_anything_starts(monkeypatch, tmp_path):
    from rrp3_sim.launch_args import LaunchArgumentError, check_rviz, missing_packages
    # A prefix holding robot_state_publisher only (as the ament index sees a colcon install).
    index = tmp_path / 'share/ament_index/resource_index/packages'
    index.mkdir(parents=True)
    (index / 'robot_state_publisher').write_text('')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    assert missing_packages(['robot_state_publisher', 'rviz2']) == ['rviz2']
    check_rviz(False)
    with pytest.raises(LaunchArgumentError, match=r'rviz:=true needs robot_state_publisher, rviz2; '
                       r'not installed: rviz2 \(apt install ros-jazzy-rviz2, or launch with rviz:=false\)'):
        check_rviz(True)


def node_variables(path: Path) -> dict:
    """name of the variable -> executable, of each ``v = Node(...)`` of a launch file."""
    out = {}
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call) \
                and getattr(node.value.func, 'id', '') == 'Node':
            kw = {k.arg: k.value for k in node.value.keywords}
            out[node.targets[0].id] = kw['executable'].value
    return out


def test_every_node_of_the_launch_files_has_its_exit_handled():
    """Each Node a launch file starts is a variable handed to exit_handler,
    with the role its exit plays; no Node is started without one."""
    from rrp3_sim import launch_args as la
    roles = {}
    for path in LAUNCH:
        tree = ast.parse(path.read_text())
        variables = node_variables(path)
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
        assert sum(getattr(c.func, 'id', '') == 'Node' for c in calls) == len(variables), \
            (path.name, 'a Node that is not a variable, so not handled')
        for c in calls:
            if getattr(c.func, 'id', '') == 'exit_handler':
                var, name, role = c.args
                assert variables.pop(var.id) == name.value, path.name
                roles[name.value] = getattr(la, role.id)
        assert not variables, (path.name, 'nodes without an exit handler', variables)
    assert roles == {'simulator': la.ENDS_RUN, 'controller': la.REQUIRED,
                     'recorder': la.REQUIRED, 'robot_state_publisher': la.OPTIONAL,
                     'rviz2': la.OPTIONAL, 'viewer': la.OPTIONAL}


def test_a_nodes_exit_ends_the_launch_with_a_status():
    """The OnProcessExit decision (launch_args.exit_outcome): a failure raises
    NodeFailed (launch then stops the rest and returns 1), the simulator's
    clean exit ends the launch with 0, and the launch's own stopping is no failure."""
    from rrp3_sim import outcome
    from rrp3_sim.launch_args import (ENDS_RUN, OPTIONAL, REQUIRED, NodeFailed,
                                      exit_outcome)
    # controller:=bogus, or a recorder refusing an existing bag: exit 2 at start.
    for name in ('controller', 'recorder'):
        with pytest.raises(NodeFailed, match=rf'^{name} exited with code 2 \(an invalid '
                           r'parameter, or it refused to start; see its output above\): '
                           r'the launch ends$'):
            exit_outcome(name, outcome.EXIT_FAILED, REQUIRED, shutting_down=False)
    with pytest.raises(NodeFailed, match=r'simulator exited with code 3 \(the integration '
                       r'diverged\)'):
        exit_outcome('simulator', outcome.EXIT_DIVERGED, ENDS_RUN, shutting_down=False)
    with pytest.raises(NodeFailed, match=r'simulator exited with code 1 \(an error'):
        exit_outcome('simulator', 1, ENDS_RUN, shutting_down=False)
    with pytest.raises(NodeFailed, match=r'rviz2 exited with code -11 \(killed by signal 11\)'):
        exit_outcome('rviz2', -11, OPTIONAL, shutting_down=False)
    # A failure while the launch stops its processes is still one ...
    with pytest.raises(NodeFailed, match='recorder exited with code 1'):
        exit_outcome('recorder', 1, REQUIRED, shutting_down=True)
    # ... but not the launch's own signals, nor a clean exit then.
    for rc in (0, -2, -15, -9):
        for role in (ENDS_RUN, REQUIRED, OPTIONAL):
            assert exit_outcome('x', rc, role, shutting_down=True) is None
    assert exit_outcome('simulator', 0, ENDS_RUN, False) == 'simulator ended its run'
    assert exit_outcome('controller', 0, REQUIRED, False) == \
        'controller exited: the run cannot go on without it'
    assert exit_outcome('rviz2', 0, OPTIONAL, False) is None       # RViz closed: the run goes on
    with pytest.raises(ValueError, match="role of x: 'main'"):
        exit_outcome('x', 0, 'main', False)


def test_launch_files_load_with_launch_ros():
    pytest.importorskip(
        'launch_ros', reason='launch_ros is not installable from PyPI on this machine; '
        'the launch files load only in a real ROS 2 Jazzy (e.g. the Docker image)')
    from launch import LaunchContext, LaunchDescription
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.utilities import perform_substitutions
    from launch_ros.actions import Node
    for path in LAUNCH:
        spec = importlib.util.spec_from_file_location(path.stem.replace('.', '_'), path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        ld = mod.generate_launch_description()
        assert isinstance(ld, LaunchDescription)
        # The nodes, as launch makes them from the arguments' defaults.
        ctx = LaunchContext()
        for e in ld.entities:
            if isinstance(e, DeclareLaunchArgument):
                ctx.launch_configurations[e.name] = perform_substitutions(ctx, e.default_value)
        nodes = [a for e in ld.entities if isinstance(e, OpaqueFunction)
                 for a in (e.execute(ctx) or []) if isinstance(a, Node)]
        assert nodes, path.name


def test_the_experiment_launch_expects_whom_it_starts():
    """record:=false must not wait for a recorder; use_sim_time:=false has no
    controller on /clock. Each count is what the nodes' own parser accepts."""
    from rrp3_ros.gate import parse_expected_subscribers
    from rrp3_sim.launch_args import expected_subscribers
    both = expected_subscribers(record=True, use_sim_time=True)
    assert both == {'simulator': ['/joint_states=2', '/ft_sensor/wrench=1', '/ee_pose=1',
                                  '/clock=2'],
                    'controller': ['/effort_controller/commands=2', '/controller/state=1']}
    alone = expected_subscribers(record=False, use_sim_time=True)
    assert alone == {'simulator': ['/joint_states=1', '/clock=1'],
                     'controller': ['/effort_controller/commands=1']}
    wall = expected_subscribers(record=False, use_sim_time=False)
    assert wall['simulator'] == ['/joint_states=1']
    from rrp3_ros import interfaces as itf
    from rrp3_sim.settings import PUBLISHED
    published = {'simulator': PUBLISHED,
                 'controller': (itf.EFFORT_COMMANDS, itf.CONTROLLER_STATE_TOPIC)}
    for e in (both, alone, wall):
        for node, entries in e.items():
            counts = parse_expected_subscribers('expected_subscribers', entries, published[node])
            assert len(counts) == len(entries) and all(n > 0 for n in counts.values())
