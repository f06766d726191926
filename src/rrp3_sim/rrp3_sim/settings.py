"""The simulator's and the recorder's parameters into their settings, without rclpy.

The parameters are defined once each, in ``config/simulator_parameters.yaml``
and ``config/recorder_parameters.yaml`` (rrp3_ros.settings reads them). The
nodes (through ValidatedParameters), their ``--help``, the scenario loader,
fast mode and sweeps build the settings here: :func:`simulator_settings`,
:func:`recorder_settings` (given values over the defaults, each checked
against its schema entry, then the node's own checks).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from datetime import datetime
from typing import Optional

import numpy as np

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros import validation as v
from rrp3_ros.gate import parse_expected_subscribers
from rrp3_ros.validation import ParameterValueError

from .bag import COMPRESSIONS, STORAGES
from .plant import INTEGRATORS, PlantError, step_ns_for_rate
from .wall import Wall, WallError

SIMULATOR_SCHEMA = ('rrp3_sim', 'simulator_parameters.yaml')
RECORDER_SCHEMA = ('rrp3_sim', 'recorder_parameters.yaml')
VIEWER_SCHEMA = ('rrp3_sim', 'viewer_parameters.yaml')

SAFE_EFFORTS = ('gravity_hold', 'zero')
#: The topics the simulator publishes (expected_subscribers names them).
PUBLISHED = (itf.JOINT_STATES, itf.WRENCH, itf.EE_POSE, itf.CLOCK)


def simulator_schema() -> st.Schema:
    return st.load_schema(*SIMULATOR_SCHEMA)


def recorder_schema() -> st.Schema:
    return st.load_schema(*RECORDER_SCHEMA)


def simulator_settings(given: dict, base: Optional[dict] = None) -> 'SimSettings':
    """Simulator parameters (dotted names) over the defaults (or ``base``), validated."""
    return st.build(simulator_schema(), given, simulator_cross_check, base)


def recorder_settings(given: dict, base: Optional[dict] = None) -> dict:
    """Recorder parameters over the defaults (or ``base``), validated."""
    return st.build(recorder_schema(), given, recorder_cross_check, base)


@dataclass(frozen=True)
class SimSettings:
    """The simulator's parameters, validated.

    The per-joint ones (q0, qd0, safe_damping, friction_viscous) are as given
    until :func:`for_robot` sizes them for the robot (``sized``): an empty q0
    is the robot's home, an empty qd0 zeros, an empty safe_damping the
    robot's hold damping (Robot.hold_damping), one safe_damping value every
    joint's."""

    step_ns: int
    mode: str
    integrator: str
    q0: np.ndarray
    qd0: np.ndarray
    robot_file: str
    robot_description: str          #: URDF text; wins over robot_file when non-empty
    tip_link: str
    check_inertia: bool
    payload_mass: float
    end_time: float
    command_timeout: float
    lockstep_timeout: float
    real_time_factor: float
    expected_subscribers: dict
    safe_effort: str
    safe_damping: np.ndarray
    friction_viscous: Optional[np.ndarray]
    wall: Optional[Wall]
    noise_std: float
    filter_cutoff: float
    seed: int
    status_file: str = ''
    sized: bool = False             #: for_robot checked the per-joint values


#: The simulator's parameters whose empty list for_robot fills from the robot
#: (initial_positions: its home, initial_velocities: zeros), and their SimSettings field.
SIZED_BY_ROBOT = {'initial_positions': 'q0', 'initial_velocities': 'qd0'}


def for_robot(s: SimSettings, robot) -> SimSettings:
    """s with its per-joint values sized for ``robot`` (the simulated one):
    ParameterValueError naming the parameter, the robot, n and its joints for
    a wrong length. Already sized settings are returned as they are."""
    if s.sized:
        return s
    q0 = (np.array(robot.home, dtype=float) if len(s.q0) == 0
          else v.per_joint('initial_positions', s.q0, robot))
    qd0 = np.zeros(robot.n) if len(s.qd0) == 0 else v.per_joint('initial_velocities', s.qd0, robot)
    damping = (np.array(robot.hold_damping) if len(s.safe_damping) == 0 else
               v.per_joint('safe_damping', s.safe_damping, robot, minimum=0.0, one=True))
    friction = (None if s.friction_viscous is None
                else v.per_joint('friction_viscous', s.friction_viscous, robot, minimum=0.0))
    return dataclasses.replace(s, q0=q0, qd0=qd0, safe_damping=damping, friction_viscous=friction,
                               sized=True)


def simulator_cross_check(p: dict) -> SimSettings:
    """The simulator's own checks of a whole parameter set (dotted names, each
    already checked against its schema entry) into SimSettings."""
    try:
        step_ns = step_ns_for_rate(v.scalar('rate', p['rate'], positive=True))
    except PlantError as e:
        raise ParameterValueError(str(e)) from None
    friction = v.vector('friction_viscous', p['friction_viscous'], n=len(p['friction_viscous']))
    if friction.tolist() == [-1.0]:
        friction = None
    else:
        friction = v.vector('friction_viscous', friction, len(friction), minimum=0.0)
    try:     # validated whether enabled or not: enabling it later must not be the first check
        wall = Wall(tuple(v.vector('wall.point', p['wall.point']).tolist()),
                    tuple(v.vector('wall.normal', p['wall.normal']).tolist()),
                    v.scalar('wall.stiffness', p['wall.stiffness']),
                    v.scalar('wall.damping', p['wall.damping']))
    except WallError as e:
        raise ParameterValueError(str(e)) from None
    if not bool(p['wall.enabled']):
        wall = None
    seed = p['ft_sensor.seed']
    return SimSettings(
        step_ns=step_ns,
        mode=p['mode'],                       # one_of<> in the schema
        integrator=v.choice('integrator', p['integrator'], INTEGRATORS),
        q0=v.vector('initial_positions', p['initial_positions'], len(p['initial_positions'])),
        qd0=v.vector('initial_velocities', p['initial_velocities'], len(p['initial_velocities'])),
        robot_file=str(p['robot_description_file']),
        robot_description=str(p['robot_description']),
        tip_link=str(p['tip_link']),
        check_inertia=bool(p['check_inertia']),
        payload_mass=v.scalar('payload_mass', p['payload_mass'], minimum=0.0),
        end_time=v.scalar('end_time', p['end_time'], minimum=0.0),
        command_timeout=v.scalar('command_timeout', p['command_timeout'], positive=True),
        lockstep_timeout=v.scalar('lockstep_timeout', p['lockstep_timeout'], positive=True),
        real_time_factor=v.scalar('real_time_factor', p['real_time_factor'], minimum=0.0),
        expected_subscribers=parse_expected_subscribers(
            'expected_subscribers', p['expected_subscribers'], PUBLISHED),
        safe_effort=v.choice('safe_effort', p['safe_effort'], SAFE_EFFORTS),
        safe_damping=v.gains('safe_damping', p['safe_damping'], len(p['safe_damping'])),
        friction_viscous=friction,
        wall=wall,
        noise_std=v.scalar('ft_sensor.noise_std', p['ft_sensor.noise_std'], minimum=0.0),
        filter_cutoff=v.scalar('ft_sensor.filter_cutoff', p['ft_sensor.filter_cutoff'], minimum=0.0),
        seed=seed,
        status_file=str(p['status_file']),
    )


def recorder_cross_check(p: dict) -> dict:
    """The recorder's own checks of a whole parameter set (each already
    checked against its schema entry) into its settings."""
    # Relative names (the default: the suite's topics) are resolved in the
    # recorder's namespace by the node (rrp3_ros.naming.resolved).
    topics = [t for t in p['topics'] if t] or list(itf.SUITE_TYPES)
    for t in topics:
        if not isinstance(t, str) or not t.strip() or t != t.strip():
            raise ParameterValueError(f'topics: {t!r} is not a topic name')
    storage = v.choice('storage', p['storage'], tuple(STORAGES))
    compression = v.choice('compression', p['compression'], COMPRESSIONS)
    if compression != 'none' and storage != 'mcap':
        raise ParameterValueError(f'compression: {compression} compresses MCAP chunks; '
                                  f'storage {storage} takes none')
    window = p['reorder_window']
    return {
        'bag': str(p['bag']) or datetime.now().strftime('rrp3_%Y%m%d_%H%M%S'),
        'storage': storage,
        'compression': compression,
        'reorder_window_ns': int(round(float(window) * 1e9)),
        'topics': topics,
        'overwrite': bool(p['overwrite']),
        'stats_file': str(p['stats_file']),
    }


def viewer_schema() -> st.Schema:
    return st.load_schema(*VIEWER_SCHEMA)


def viewer_cross_check(p: dict) -> dict:
    """The viewer's own checks of a whole parameter set (each already checked
    against its schema entry) into its settings."""
    host = p['host']
    if not host.strip():
        raise ParameterValueError(f'host: expected an address such as 127.0.0.1, got {host!r}')
    port = p['port']
    nodes = [n for n in p['parameter_nodes'] if n]
    for n in nodes:
        if not isinstance(n, str) or '/' in n.strip('/') or '.' in n:
            raise ParameterValueError(f'parameter_nodes: {n!r} is not a node name')
    rate = p['frames_rate']
    robot = v.robot_of(p)
    return {'host': host.strip(), 'port': port, 'nodes': [n.strip('/') for n in nodes],
            'frames_period_s': 1.0 / rate, 'robot': robot}


def viewer_settings(given: dict, base: Optional[dict] = None) -> dict:
    """Viewer parameters over the defaults (or ``base``), validated."""
    return st.build(viewer_schema(), given, viewer_cross_check, base)
