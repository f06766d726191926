"""Checks of parameter values, shared by the laws and the nodes.

Each check raises ParameterValueError whose message names the parameter, the
value and what was expected, so a node can refuse a bad value with a reason.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np


class ParameterValueError(ValueError):
    """A parameter value is invalid; str() names the parameter and the reason."""


def plain(value):
    """value as a message prints it: numpy scalars and arrays (and tuples and
    lists holding them) as plain Python numbers and lists, so that a refusal
    reads ``[0.0, 1.0]`` and never ``[np.float64(0.0), ...]``."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list):
        return [plain(x) for x in value]
    if isinstance(value, tuple):
        return tuple(plain(x) for x in value)
    return value


def vector(name: str, value, n: int = 3, minimum: float | None = None,
           positive: bool = False) -> np.ndarray:
    """value as a float array of length n, finite, optionally >= minimum or > 0."""
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterValueError(f'{name} must be {n} numbers, got {plain(value)!r}') from None
    if v.shape != (n,):
        raise ParameterValueError(f'{name} must have {n} values, got {len(v)}: {v.tolist()}')
    if not np.all(np.isfinite(v)):
        raise ParameterValueError(f'{name} must be finite, got {v.tolist()}')
    if minimum is not None and np.any(v < minimum):
        raise ParameterValueError(f'{name} must be >= {minimum}, got {v.tolist()}')
    if positive and np.any(v <= 0.0):
        raise ParameterValueError(f'{name} must be > 0, got {v.tolist()}')
    return v


def gains(name: str, value, n: int = 3) -> np.ndarray:
    """A per-joint (or per-axis) gain vector: n finite values >= 0."""
    return vector(name, value, n, minimum=0.0)


def scalar(name: str, value, minimum: float | None = None, positive: bool = False) -> float:
    """A finite float, optionally >= minimum or > 0."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterValueError(f'{name} must be a number, got {plain(value)!r}') from None
    if not math.isfinite(x):
        raise ParameterValueError(f'{name} must be finite, got {x}')
    if minimum is not None and x < minimum:
        raise ParameterValueError(f'{name} must be >= {minimum}, got {x}')
    if positive and x <= 0.0:
        raise ParameterValueError(f'{name} must be > 0, got {x}')
    return x


def choice(name: str, value: str, options: Sequence[str]) -> str:
    """value, which must be one of options."""
    if value not in options:
        raise ParameterValueError(
            f'{name} must be one of {", ".join(options)}; got {plain(value)!r}')
    return value


def rotation(name: str, value) -> np.ndarray:
    """A rotation matrix from 9 numbers (row-major), checked orthonormal, det +1."""
    v = vector(name, value, 9)
    r = v.reshape(3, 3)
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-6) or np.linalg.det(r) < 0.0:
        raise ParameterValueError(
            f'{name} must be a rotation matrix (9 numbers, row-major, orthonormal, '
            f'det +1), got {v.tolist()}')
    return r


def robot_model(robot_description_file: str, payload_mass, robot_description: str = '',
                tip_link: str = '', check_inertia: bool = True):
    """The robot model of the parameters robot_description (URDF text, as
    robot_state_publisher and ros2_control take it; when non-empty it wins),
    else robot_description_file (a robot YAML or a .urdf; "" = the packaged
    robot.yaml), the chain ending at tip_link ("" = the URDF's only leaf), with
    payload_mass [kg, >= 0, a point mass at the end-effector origin added to
    the last link]; ParameterValueError naming the parameter. ``check_inertia``
    False accepts physically invalid link inertias as published (the classic
    Puma 560's; rrp3_description.load_robot's check_inertia)."""
    from rrp3_description import load_robot, load_robot_description
    mass = scalar('payload_mass', payload_mass, minimum=0.0)
    tip = str(tip_link).strip() or None
    if str(robot_description).strip():
        try:
            robot = load_robot_description(str(robot_description), tip_link=tip,
                                           check_inertia=bool(check_inertia))
        except (OSError, ValueError) as e:
            raise ParameterValueError(f'robot_description: {e}') from None
    else:
        try:
            robot = load_robot(str(robot_description_file) or None, tip_link=tip,
                               check_inertia=bool(check_inertia))
        except (OSError, ValueError) as e:
            raise ParameterValueError(f'robot_description_file: {e}') from None
    return robot.with_payload(mass)


def robot_of(p: dict, payload_mass=0.0):
    """robot_model of a node's parameters (dotted names): robot_description,
    robot_description_file, tip_link, check_inertia."""
    return robot_model(p['robot_description_file'], payload_mass, p.get('robot_description', ''),
                       p.get('tip_link', ''), p.get('check_inertia', True))


def joints_of(robot) -> str:
    """"7 values (one per joint of panda: panda_joint1, ...)": how many values
    a per-joint parameter of this robot takes, for a message."""
    return (f'{robot.n} values (one per joint of {robot.params.name}: '
            f'{", ".join(robot.joint_names)})')


def per_joint(name: str, value, robot, minimum: float | None = None, one: bool = False,
              report_default: bool = False) -> np.ndarray:
    """A per-joint parameter of ``robot``: n finite values (optionally >=
    minimum); with ``one``, a single value applies to every joint. A wrong
    length is a ParameterValueError naming the parameter, the robot, n and
    its joint names; with ``report_default`` (the parameter's default is the
    report arm's 3 values), 3 values also say so and what to give."""
    try:
        x = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterValueError(f'{name} must be {joints_of(robot)}, '
                                  f'got {plain(value)!r}') from None
    n = robot.n
    if one and x.shape == (1,):
        x = np.full(n, x[0])
    if x.shape != (n,):
        either = ' or 1 (for every joint)' if one else ''
        hint = (f" (3 values are the report arm's default: give {name} for this arm)"
                if report_default and len(x) == 3 else '')
        raise ParameterValueError(f'{name} must have {joints_of(robot)}{either}, got {len(x)}: '
                                  f'{x.tolist()}{hint}')
    return vector(name, x, n, minimum=minimum)
