"""What the launch files compute from their arguments, without `launch`.

The launch files (launch/*.launch.py) call these, so that the logic is tested
where `launch` and `launch_ros` are not installable (PyPI has neither):
the arguments' parsing, whom the nodes expect, and what a node's exit does
to the launch (exit_outcome, behind every node's OnProcessExit: exit_handler).
"""
from __future__ import annotations

import re
from typing import Iterable, Optional

import yaml

from rrp3_ros import interfaces as itf

from . import outcome

#: What a node's exit means to the launch (exit_outcome): the simulator's exit
#: ends the run; a required node's (controller, recorder) ends it too, as the
#: run cannot go on without it; an optional one (RViz, robot_state_publisher)
#: closed by its user leaves the run going. Any of them failing ends the launch.
ENDS_RUN, REQUIRED, OPTIONAL = 'ends_run', 'required', 'optional'
#: What the suite's nodes' exit codes mean (rrp3_sim.outcome).
EXIT_MEANINGS = {outcome.EXIT_FAILED: 'an invalid parameter, or it refused to start; '
                                      'see its output above',
                 outcome.EXIT_DIVERGED: 'the integration diverged'}

#: The packages rviz:=true needs (optional: not needed for anything else).
RVIZ_PACKAGES = ('robot_state_publisher', 'rviz2')


class LaunchArgumentError(ValueError):
    """A launch argument is invalid or needs a package that is missing; the message says which."""


def flag(name: str, text: str) -> bool:
    """A boolean launch argument ('true'/'false', as launch's IfCondition takes them)."""
    t = text.strip().lower()
    if t not in ('true', 'false', '1', '0'):
        raise LaunchArgumentError(f'{name}:={text}: expected true or false')
    return t in ('true', '1')


def given_parameters(args: dict, names: Iterable[str]) -> dict:
    """The launch arguments among names that were given (non-empty), as node
    parameters parsed the way ``-p name:=value`` is (YAML): ``q_desired:=[0.8,0,0.6]``
    becomes a list. Empty ones are left out, so the params file's values stay."""
    out = {}
    for n in names:
        text = str(args.get(n, '')).strip()
        if text:
            try:
                out[n] = yaml.safe_load(text)
            except yaml.YAMLError as e:
                raise LaunchArgumentError(f'{n}:={text}: not a valid value ({e})') from None
    return out


#: A ROS namespace: tokens of letters, digits and _ (not starting with a
#: digit) separated by /.
_NAMESPACE = re.compile(r'/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*/?')
#: The remap rule that makes a node other than the suite's (robot_state_publisher,
#: RViz) follow the clock of its namespace, as the suite's nodes do by themselves
#: (rrp3_ros.interfaces.CLOCK_RULE; README, "Interfaces").
CLOCK_REMAPPINGS = [itf.CLOCK_RULE]


def namespace(text: str) -> Optional[str]:
    """The namespace launch argument: None for none (empty), else the absolute
    namespace every node of the launch runs in (``arm1`` -> ``/arm1``)."""
    t = str(text).strip()
    if not t or t == '/':
        return None
    if not _NAMESPACE.fullmatch(t):
        raise LaunchArgumentError(f'namespace:={text}: not a ROS namespace (expected e.g. /arm1: '
                                  'letters, digits and _, not starting with a digit, between /)')
    return '/' + t.strip('/')


def expected_subscribers(record: bool, use_sim_time: bool) -> dict:
    """The expected_subscribers (README, "Lockstep protocol") of the experiment
    launch's simulator and controller, from whom the launch starts: the
    controller (on /joint_states, and on /clock when it follows it), the
    simulator (on the commands) and, with record, the recorder (on every
    topic). Entries whose count is 0 are left out."""
    r, c = int(record), int(use_sim_time)
    sim = {'/joint_states': 1 + r, '/ft_sensor/wrench': r, '/ee_pose': r, '/clock': r + c}
    ctl = {'/effort_controller/commands': 1 + r, '/controller/state': r}
    return {node: [f'{t}={n}' for t, n in counts.items() if n > 0]
            for node, counts in (('simulator', sim), ('controller', ctl))}


def missing_packages(packages: Iterable[str]) -> list[str]:
    """The packages not found in the ament index (as `ros2 run` would not find them)."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    missing = []
    for p in packages:
        try:
            get_package_prefix(p)
        except (PackageNotFoundError, OSError, ValueError):
            missing.append(p)
    return missing


def check_rviz(rviz: bool) -> None:
    """LaunchArgumentError naming what rviz:=true lacks, before anything starts."""
    missing = missing_packages(RVIZ_PACKAGES) if rviz else []
    if missing:
        raise LaunchArgumentError(
            f'rviz:=true needs {", ".join(RVIZ_PACKAGES)}; not installed: {", ".join(missing)} '
            f'(apt install {" ".join("ros-jazzy-" + m.replace("_", "-") for m in missing)}, '
            'or launch with rviz:=false)')


#: The parameters that name a node's robot (the simulator's, the controller's, the viewer's).
ROBOT_PARAMETERS = ('robot_description', 'robot_description_file', 'tip_link', 'check_inertia')


def node_section(params_file: str, node: str) -> dict:
    """The parameters params_file gives node: its ``/**`` section, then the
    node's own in any namespace (``/**/node``), then ``node`` or ``/node`` over it; {} without a file."""
    doc = {}
    if params_file:
        try:
            with open(params_file, encoding='utf-8') as f:
                doc = yaml.safe_load(f) or {}
        except OSError as e:
            raise LaunchArgumentError(f'params_file:={params_file}: {e.strerror}') from None
        except yaml.YAMLError as e:
            raise LaunchArgumentError(f'params_file:={params_file}: not valid YAML ({e})') from None
    out: dict = {}
    for section in ('/**', '/**/' + node, node, '/' + node):
        p = ((doc.get(section) or {}).get('ros__parameters') or {}) if isinstance(doc, dict) else {}
        out.update(p if isinstance(p, dict) else {})
    return out


def robot_parameters(params_file: str, node: str = 'simulator') -> dict:
    """The ROBOT_PARAMETERS params_file gives node (node_section)."""
    p = node_section(params_file, node)
    return {k: p[k] for k in ROBOT_PARAMETERS if k in p}


def robot_urdf(robot: dict) -> tuple[str, bool]:
    """(the URDF text of the robot that ROBOT_PARAMETERS ``robot`` name, whether
    it is a URDF given as such): robot_description itself; a .urdf file's text
    (a path or package://); for a robot YAML (empty: the packaged one) the URDF
    rrp3_description.urdf.generate_urdf makes of it, False. robot_state_publisher
    gets this text, so that it shows the arm the nodes run. LaunchArgumentError
    naming the file if it cannot be read."""
    from rrp3_description.params import load_params
    from rrp3_description.paths import packaged_robot_yaml, resolve_robot_path
    from rrp3_description.urdf import generate_urdf
    text = str(robot.get('robot_description', '') or '')
    if text.strip():
        return text, True
    name = str(robot.get('robot_description_file', '') or '')
    try:
        path = resolve_robot_path(name) if name else packaged_robot_yaml()
        if path.suffix.lower() == '.urdf':
            return path.read_text(encoding='utf-8'), True
        return generate_urdf(load_params(path, check_inertia=bool(
            robot.get('check_inertia', True)))), False
    except (OSError, ValueError) as e:
        raise LaunchArgumentError(f'robot_description_file:={name}: {e}') from None


def urdf_parameters(robot: dict) -> dict:
    """What the launch passes a node besides params_file for the robot
    ``robot`` (robot_parameters): robot_description, the URDF text, when
    the robot is a URDF (the text robot_state_publisher gets, as
    ros2_control takes it); {} for a robot YAML."""
    text, is_urdf = robot_urdf(robot)
    return {'robot_description': text} if is_urdf else {}


def viewer_parameters(params_file: str, view_port: str = '') -> dict:
    """The viewer's parameters in a launch with view:=true: the simulated
    robot's ROBOT_PARAMETERS from the simulator's section of params_file
    (or its ``/**`` section), and view_port when given (empty: the viewer's
    default). The viewer shows the arm the simulator runs."""
    out = {k: (str(x) if k != 'check_inertia' else bool(x))
           for k, x in robot_parameters(params_file).items()}
    if str(view_port).strip():
        try:
            out['port'] = int(str(view_port).strip())
        except ValueError:
            raise LaunchArgumentError(f'view_port:={view_port}: expected a port number') from None
    return out


class NodeFailed(RuntimeError):
    """A node of the launch failed. Raised in its OnProcessExit handler: launch
    logs the message, shuts every other process down and returns 1 (the
    launch's only way to a non-zero exit status, LaunchService.run)."""


def exit_outcome(name: str, returncode: int, role: str, shutting_down: bool) -> Optional[str]:
    """What the exit of node ``name`` (with ``returncode``; ``role`` ENDS_RUN,
    REQUIRED or OPTIONAL) does to a launch (``shutting_down``: it is ending
    already): None, nothing; a reason string, end the launch cleanly (exit
    status 0); NodeFailed raised, end it as a failure (exit status 1).

    A failure is a non-zero exit, except a signal's while the launch stops
    its processes (it sent it)."""
    if role not in (ENDS_RUN, REQUIRED, OPTIONAL):
        raise ValueError(f'role of {name}: {role!r}, expected {ENDS_RUN}, {REQUIRED} or {OPTIONAL}')
    if returncode != 0:
        if shutting_down and returncode < 0:
            return None                     # stopped by the launch's own signals
        meaning = (f'killed by signal {-returncode}' if returncode < 0
                   else EXIT_MEANINGS.get(returncode, 'an error (see its output above)'))
        raise NodeFailed(f'{name} exited with code {returncode} ({meaning}): the launch ends')
    if shutting_down:
        return None
    if role == ENDS_RUN:
        return f'{name} ended its run'
    if role == REQUIRED:
        return f'{name} exited: the run cannot go on without it'
    return None


def exit_handler(action, name: str, role: str):
    """The RegisterEventHandler(OnProcessExit) of one node of a launch file:
    exit_outcome on its exit (needs `launch`, imported here)."""
    from launch.actions import EmitEvent, RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch.events import Shutdown

    def on_exit(event, context):
        reason = exit_outcome(name, event.returncode, role, context.is_shutdown)
        return None if reason is None else [EmitEvent(event=Shutdown(reason=reason))]
    return RegisterEventHandler(OnProcessExit(target_action=action, on_exit=on_exit))
