"""The controller's parameters into its settings, without rclpy.

The parameters are defined once, in ``config/controller_parameters.yaml``
(rrp3_ros.settings reads it): the node's own (every parameter no law names)
and the laws' (the names in each law class's ``parameters``), with each
law's default gains under ``laws``. The controller node (through
ValidatedParameters), ``controller --help``, the scenario loader, fast mode
and sweeps all build the controller's settings here.
"""
from __future__ import annotations

from typing import Optional

import numpy as np

from rrp3_ros import interfaces as itf
from rrp3_ros import settings as st
from rrp3_ros import validation as v
from rrp3_ros.gate import parse_expected_subscribers
from rrp3_ros.validation import ParameterValueError

from .laws import JOINT, LAWS, TASK

#: The controller's schema file (in the package's share/config).
SCHEMA_FILE = ('rrp3_controllers', 'controller_parameters.yaml')
#: The parameter that holds the target, by the space of the law's reference.
TARGET = {JOINT: 'q_desired', TASK: 'x_desired'}
#: The topics the controller publishes, as expected_subscribers names them.
PUBLISHED = (itf.EFFORT_COMMANDS, itf.CONTROLLER_STATE_TOPIC)


def schema(laws: Optional[dict] = None) -> st.Schema:
    """The controller's whole schema (every parameter of every law);
    ValueError if a law names a parameter the schema lacks, or the schema's
    `laws` block a law or a parameter that is not one."""
    full = st.load_schema(*SCHEMA_FILE)
    check_schema(full, LAWS if laws is None else laws)
    return full


def check_schema(full: st.Schema, laws: dict) -> None:
    where = full.path or 'controller schema'
    for name, law in laws.items():
        missing = [p for p in law.parameters if p not in full]
        if missing:
            raise ValueError(f'{where}: law {name} reads {", ".join(missing)}, which the '
                             'schema does not define')
    for name, gains in (full.extra.get('laws') or {}).items():
        if name not in laws:
            raise ValueError(f'{where}: laws.{name}: no such law; laws: {", ".join(laws)}')
        for p in gains:
            if p not in laws[name].parameters:
                raise ValueError(f'{where}: laws.{name}.{p}: {name} reads no parameter {p} '
                                 f'(its parameters: {", ".join(laws[name].parameters)})')


def node_parameters(full: st.Schema, laws: Optional[dict] = None) -> list[str]:
    """The parameters the node itself reads: those no law names."""
    laws = LAWS if laws is None else laws
    read = {p for law in laws.values() for p in law.parameters}
    return [n for n in full.params if n not in read]


def law_schema(law_name: str, laws: Optional[dict] = None) -> st.Schema:
    """The parameters a node running law_name declares (the node's own, then
    the law's), with that law's defaults (ParameterValueError for an unknown law)."""
    laws = LAWS if laws is None else laws
    law = laws.get(law_name)
    if law is None:
        raise ParameterValueError(f'controller: unknown law {law_name!r}; valid: '
                                  + ', '.join(laws))
    full = schema(laws)
    gains = (full.extra.get('laws') or {}).get(law_name, {})
    defaults = {'controller': law_name, **gains}
    try:
        return full.subset(node_parameters(full, laws) + list(law.parameters),
                           {k: full.check(k, x) for k, x in defaults.items()})
    except ParameterValueError as e:
        raise ValueError(f'{full.path}: laws.{law_name}: {e}') from None


def defaults(law_name: str) -> dict:
    """Every default of a node running law_name (its own and its law's)."""
    return law_schema(law_name).defaults()


def controller_robot(p: dict):
    """The model the controller believes: robot_description, else
    robot_description_file (empty: the packaged robot), up to tip_link, with
    payload_mass at the end-effector, check_inertia (raises ParameterValueError)."""
    return v.robot_of(p, p['payload_mass'])


def check_joint_target(robot, q) -> None:
    """ParameterValueError naming q_desired and the joint limits it breaks
    (the controller's model: robot.yaml's limits)."""
    q = np.asarray(q, dtype=float)
    bad = [f'{j} = {x:g} outside [{lo:g}, {hi:g}]'
           for j, x, lo, hi in zip(robot.joint_names, q.tolist(), robot.lower.tolist(),
                                   robot.upper.tolist()) if not lo <= x <= hi]
    if bad:
        raise ParameterValueError(
            f'q_desired = {q.tolist()} is outside the joint limits of the controller\'s model '
            f'({"; ".join(bad)}); a joint-space target must be reachable')


def law_settings(law_cls, robot, p: dict) -> dict:
    """The law's settings from a full parameter set (raises ParameterValueError;
    a law that cannot run on this arm is refused first, with its reason)."""
    why = law_cls.unsupported(robot)
    if why is not None:
        raise ParameterValueError(f'controller: {law_cls.name} cannot run on {robot.params.name} '
                                  f'({robot.n} joints: {", ".join(robot.joint_names)}): {why}')
    name = TARGET[law_cls.space]
    if law_cls.space == JOINT:        # one per joint; a task-space target is a 3-D point
        target = v.per_joint(name, p[name], robot, report_default=True)
        check_joint_target(robot, target)
    else:
        target = v.vector(name, p[name], 3)
    law = law_cls(robot, **{k: p[k] for k in law_cls.parameters})
    return {
        'law': law,
        'target': target,
        'warning': law.check_target(target),
        'trajectory_duration': v.scalar('trajectory_duration', p['trajectory_duration'],
                                        minimum=0.0),
    }


def build_settings(p: dict, robot=None, laws: Optional[dict] = None) -> dict:
    """A node's whole parameter set (checked against its schema) into the
    controller's settings: the law's, plus expected_subscribers parsed.
    ``robot``: the believed model, if already loaded (it is read-only)."""
    laws = LAWS if laws is None else laws
    robot = controller_robot(p) if robot is None else robot
    law_cls = laws[p['controller']]
    return {**law_settings(law_cls, robot, p), 'robot': robot,
            'expected_subscribers': parse_expected_subscribers(
                'expected_subscribers', p['expected_subscribers'], PUBLISHED)}


def resolve(given: dict, laws: Optional[dict] = None) -> tuple[dict, dict]:
    """Given controller parameters (dotted names; `controller` names the law,
    default the schema's) over that law's defaults: (every parameter's value,
    the settings). ParameterValueError naming what is wrong: an unknown law,
    a parameter the law does not read, a bad value."""
    laws = LAWS if laws is None else laws
    name = given.get('controller', schema(laws).params['controller'].default)
    sch = law_schema(name, laws)
    unknown = [k for k in given if k not in sch]
    if unknown:
        raise ParameterValueError(f'{unknown[0]}: not a parameter of {name}; expected one of '
                                  + ', '.join(sorted(sch.params)))
    values = st.build(sch, given)
    return values, build_settings(values, laws=laws)
