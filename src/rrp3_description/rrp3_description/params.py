"""Robot parameters: immutable dataclasses and the validating robot.yaml loader.

Units are SI (REP 103): m, rad, kg, kg m^2, N, N m, s.  The YAML layout is
documented in ``config/robot.yaml``.  Every error is a
:class:`RobotDescriptionError` naming the file, the field path and what was
expected.

A robot's constant transforms (base, one per joint, end-effector) are DH rows
(:class:`DHRow`, from robot.yaml) or general rigid transforms
(:class:`Transform`, from a URDF, see :mod:`.urdf_loader`); the model reads
either through ``JointParams.row``, ``RobotParams.base_row`` and
``RobotParams.ee_row`` (flat 12-tuples, see :mod:`.model`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from .angles import exact_cos_sin, parse_angle
from .errors import RobotDescriptionError

__all__ = [
    "DHRow", "Transform", "dh_constant", "JointLimits", "Inertia", "LinkParams", "MotorParams", "FrictionParams",
    "JointParams", "RobotParams", "load_params", "params_from_dict", "inertia_problem",
]

JointType = Literal["revolute", "continuous", "prismatic"]
#: A constant transform as a flat 12-tuple: rotation row-major, then translation.
Flat12 = tuple[float, ...]

#: The YAML loader of robot.yaml: libyaml's when PyYAML has it (~9x faster
#: to parse than the pure-Python one; the same tree: the constructor and the
#: resolver are PyYAML's in both, tested). A node, a fast run and the analysis
#: each load a robot, a sweep does so for every run.
YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
#: The YAML dumper of the files the tools write (a bag's metadata, params
#: files, a sweep's scenario of each run): libyaml's emitter when PyYAML has
#: it, ~5x faster than the pure-Python SafeDumper and the same text for these
#: documents (plain mappings, lists, strings and numbers: the representer,
#: which formats the numbers, is PyYAML's in both; tested).
YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


@dataclass(frozen=True)
class DHRow:
    """Standard DH row (Siciliano sec. 2.8.2): A = Rz(theta) Tz(d) Tx(a) Rx(alpha).

    a, d in m; alpha, theta in rad.  For a joint row, theta (revolute) or d
    (prismatic) is the constant offset added to the joint variable.
    """
    a: float
    alpha: float
    d: float
    theta: float


def dh_constant(row: DHRow) -> Flat12:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as a flat 12-tuple (Siciliano eq. 2.52)."""
    ct, st = exact_cos_sin(row.theta)
    ca, sa = exact_cos_sin(row.alpha)
    return (ct, -st * ca, st * sa,
            st, ct * ca, -ct * sa,
            0.0, sa, ca,
            row.a * ct, row.a * st, row.d)


@dataclass(frozen=True)
class Transform:
    """A constant rigid transform, not a DH row (a URDF chain's): ``flat`` is
    (r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz), the rotation
    row-major, then the translation in m."""
    flat: Flat12

    def __post_init__(self) -> None:
        if len(self.flat) != 12:
            raise ValueError(f"a Transform has 12 components, got {len(self.flat)}")
        object.__setattr__(self, "flat", tuple(float(x) for x in self.flat))

    @property
    def matrix(self) -> np.ndarray:
        """The 4x4 homogeneous matrix."""
        f = self.flat
        return np.array([[f[0], f[1], f[2], f[9]], [f[3], f[4], f[5], f[10]],
                         [f[6], f[7], f[8], f[11]], [0.0, 0.0, 0.0, 1.0]])


def _row(value: "DHRow | Transform") -> Flat12:
    return value.flat if isinstance(value, Transform) else dh_constant(value)


@dataclass(frozen=True)
class JointLimits:
    """Position limits (rad or m), velocity (rad/s or m/s), effort (N m or N).

    A continuous joint (URDF) has lower = -inf, upper = inf; a URDF joint
    without velocity or effort limits has inf there.
    """
    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class Inertia:
    """Inertia tensor about the link's centre of mass, in the axes of the link's
    model frame (its DH frame for robot.yaml), kg m^2."""
    ixx: float
    iyy: float
    izz: float
    ixy: float
    ixz: float
    iyz: float

    @property
    def matrix(self) -> np.ndarray:
        """The symmetric 3x3 tensor."""
        return np.array([[self.ixx, self.ixy, self.ixz],
                         [self.ixy, self.iyy, self.iyz],
                         [self.ixz, self.iyz, self.izz]])


@dataclass(frozen=True, eq=False)
class LinkParams:
    """A link: mass (kg), centre of mass (m, in its model frame: its DH frame for
    robot.yaml; read-only (3,)), inertia."""
    name: str
    mass: float
    com: np.ndarray
    inertia: Inertia


@dataclass(frozen=True)
class MotorParams:
    """Joint motor (Siciliano sec. 7.3): gear ratio k_r (-), rotor spin inertia
    I_m (kg m^2, about the rotor axis), rotor mass m_m (kg)."""
    gear_ratio: float = 0.0
    rotor_inertia: float = 0.0
    rotor_mass: float = 0.0


@dataclass(frozen=True)
class FrictionParams:
    """Joint friction tau_f = F_v qd + F_s sign(qd): viscous F_v (N m s/rad or
    N s/m), Coulomb F_s (N m or N)."""
    viscous: float = 0.0
    coulomb: float = 0.0


@dataclass(frozen=True, eq=False)
class JointParams:
    """One joint, its constant transform, limits, the link it moves, motor and friction.

    ``dh``: the DH row (robot.yaml) or a :class:`Transform` (a URDF chain:
    from the joint's moving frame, z = its axis, to the next joint's frame);
    :attr:`row` is it as a flat 12-tuple either way.
    """
    name: str
    type: JointType
    dh: "DHRow | Transform"
    limits: JointLimits
    link: LinkParams
    motor: MotorParams
    friction: FrictionParams

    @property
    def revolute(self) -> bool:
        """True for a revolute or continuous joint, False for a prismatic one."""
        return self.type != "prismatic"

    @property
    def row(self) -> Flat12:
        """The constant transform of the joint as a flat 12-tuple (:func:`dh_constant` of a DH row)."""
        return _row(self.dh)


@dataclass(frozen=True, eq=False)
class RobotParams:
    """The whole parameter tree of robot.yaml or a URDF chain (gravity: read-only
    (3,), m/s^2, base frame).  ``base_dh``, ``ee_dh``: DH rows (robot.yaml) or
    :class:`Transform` s (a URDF); :attr:`base_row`, :attr:`ee_row` as flat 12-tuples."""
    name: str
    base_frame: str
    ee_frame: str
    gravity: np.ndarray
    base_dh: "DHRow | Transform"
    joints: tuple[JointParams, ...]
    ee_dh: "DHRow | Transform"
    source: str
    #: The rest pose (n,): robot.yaml's optional ``home``; None = the middle of
    #: each joint's range (:attr:`home_positions`).
    home: "tuple[float, ...] | None" = None
    #: The damping of a safe hold, per joint [N m s/rad | N s/m]: robot.yaml's
    #: optional ``hold_damping``; None = derived from the model (Robot.hold_damping).
    hold_damping: "tuple[float, ...] | None" = None

    @property
    def home_positions(self) -> tuple[float, ...]:
        """The rest pose: ``home`` if given, else the middle of each joint's range
        (0 for a joint without finite limits): as far from the stops as the joint
        goes (the Panda's elbow, joint 4 in [-3.07, -0.07] rad, rests at -1.57; its
        joint 6, in [-0.02, 3.75], at 1.87)."""
        if self.home is not None:
            return tuple(self.home)
        mid = [0.5 * (j.limits.lower + j.limits.upper) for j in self.joints]
        return tuple(m if math.isfinite(m) else 0.0 for m in mid)

    @property
    def base_row(self) -> Flat12:
        """base_link -> frame 0 (the first joint's frame) as a flat 12-tuple."""
        return _row(self.base_dh)

    @property
    def ee_row(self) -> Flat12:
        """frame n -> end-effector as a flat 12-tuple."""
        return _row(self.ee_dh)

    @property
    def is_dh(self) -> bool:
        """True when every constant transform is a DH row (a robot.yaml model)."""
        return not any(isinstance(x, Transform) for x in (self.base_dh, self.ee_dh, *(j.dh for j in self.joints)))


def load_params(path: str | Path, check_inertia: bool = True) -> RobotParams:
    """Read and validate a robot.yaml file.

    ``check_inertia=False`` accepts link inertia tensors that are not
    physically valid (see :func:`inertia_problem`) and massless links as they
    are: for published models such as the classic Puma 560 (a massless link 1,
    link 3's tensor breaking the triangle inequality).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise RobotDescriptionError(f"{path}: cannot read the file: {exc.strerror or exc}") from exc
    try:
        data = yaml.load(text, Loader=YAML_LOADER)
    except yaml.YAMLError as exc:
        raise RobotDescriptionError(f"{path}: not valid YAML: {exc}") from exc
    return params_from_dict(data, source=str(path), check_inertia=check_inertia)


def params_from_dict(data: Any, source: str = "<dict>", check_inertia: bool = True) -> RobotParams:
    """Validate an already-parsed YAML tree (``source`` names it in errors)."""
    return _Reader(source, check_inertia).robot(data)


def inertia_problem(matrix: np.ndarray) -> str:
    """Why a 3x3 inertia tensor about the CoM is not physically valid, or "" if it is:
    it must be positive definite and its principal moments must satisfy the
    triangle inequality I1 + I2 >= I3 (to 1e-12 relative)."""
    moments = np.linalg.eigvalsh(matrix)
    if moments[0] <= 0:
        return f"a positive definite tensor (principal moments {moments.tolist()})"
    tol = 1e-12 * moments[2]
    if moments[0] + moments[1] < moments[2] - tol:
        return ("principal moments satisfying the triangle inequality "
                f"(I1 + I2 >= I3; got {moments.tolist()})")
    return ""


_KEYS_JOINT = {"name", "type", "dh", "limits", "link", "motor", "friction"}


class _Reader:
    def __init__(self, source: str, check_inertia: bool = True) -> None:
        self.source = source
        self.check_inertia = check_inertia

    def fail(self, path: str, expected: str, got: Any = None, show: bool = True) -> RobotDescriptionError:
        tail = f", got {got!r}" if show else ""
        return RobotDescriptionError(f"{self.source}: {path}: expected {expected}{tail}")

    def mapping(self, data: Any, path: str, required: set[str], optional: set[str] = frozenset()) -> dict:
        if not isinstance(data, dict):
            raise self.fail(path or "<top level>", "a mapping", data)
        missing = sorted(required - data.keys())
        if missing:
            where = f"{path}.{missing[0]}" if path else missing[0]
            raise RobotDescriptionError(f"{self.source}: {where}: missing; expected this required key")
        if path:  # top level may carry sections of other packages
            unknown = sorted(set(data) - required - set(optional))
            if unknown:
                raise self.fail(f"{path}.{unknown[0]}", f"no such key (allowed: {', '.join(sorted(required | set(optional)))})", show=False)
        return data

    def number(self, value: Any, path: str, *, angle: bool = False, check: str = "") -> float:
        if angle:
            try:
                x = parse_angle(value)
            except ValueError as exc:
                raise RobotDescriptionError(f"{self.source}: {path}: expected {exc}") from None
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(path, "a number", value)
        else:
            x = float(value)
        if not math.isfinite(x):
            raise self.fail(path, "a finite number", value)
        if check == "positive" and not x > 0:
            raise self.fail(path, "a positive number", value)
        if check == "nonnegative" and not x >= 0:
            raise self.fail(path, "a non-negative number", value)
        return x

    def string(self, value: Any, path: str) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(path, "a non-empty string", value)
        return value

    def vector3(self, value: Any, path: str) -> np.ndarray:
        if not isinstance(value, (list, tuple)) or len(value) != 3:
            raise self.fail(path, "a list of 3 numbers", value)
        arr = np.array([self.number(v, f"{path}[{i}]") for i, v in enumerate(value)])
        arr.setflags(write=False)
        return arr

    def dh(self, data: Any, path: str) -> DHRow:
        d = self.mapping(data, path, {"a", "alpha", "d", "theta"})
        return DHRow(a=self.number(d["a"], f"{path}.a"),
                     alpha=self.number(d["alpha"], f"{path}.alpha", angle=True),
                     d=self.number(d["d"], f"{path}.d"),
                     theta=self.number(d["theta"], f"{path}.theta", angle=True))

    def limits(self, data: Any, path: str, revolute: bool) -> JointLimits:
        d = self.mapping(data, path, {"lower", "upper", "velocity", "effort"})
        lo = self.number(d["lower"], f"{path}.lower", angle=revolute)
        hi = self.number(d["upper"], f"{path}.upper", angle=revolute)
        if lo > hi:
            raise self.fail(f"{path}.lower", f"lower <= upper (upper = {hi!r})", d["lower"])
        return JointLimits(lower=lo, upper=hi,
                           velocity=self.number(d["velocity"], f"{path}.velocity", check="positive"),
                           effort=self.number(d["effort"], f"{path}.effort", check="positive"))

    def inertia(self, data: Any, path: str) -> Inertia:
        keys = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")
        d = self.mapping(data, path, set(keys))
        inertia = Inertia(*(self.number(d[k], f"{path}.{k}") for k in keys))
        problem = inertia_problem(inertia.matrix) if self.check_inertia else ""
        if problem:
            raise self.fail(path, problem + "; load with check_inertia=False to accept it as published",
                            show=False)
        return inertia

    def link(self, data: Any, path: str) -> LinkParams:
        d = self.mapping(data, path, {"name", "mass", "com", "inertia"})
        if self.check_inertia and d["mass"] == 0 and not isinstance(d["mass"], bool):
            raise self.fail(f"{path}.mass", "a positive number (load with check_inertia=False to accept "
                            "a massless link as published)", d["mass"])
        return LinkParams(name=self.string(d["name"], f"{path}.name"),
                          mass=self.number(d["mass"], f"{path}.mass",
                                           check="positive" if self.check_inertia else "nonnegative"),
                          com=self.vector3(d["com"], f"{path}.com"),
                          inertia=self.inertia(d["inertia"], f"{path}.inertia"))

    def motor(self, data: Any, path: str) -> MotorParams:
        if data is None:
            return MotorParams()
        d = self.mapping(data, path, set(), {"gear_ratio", "rotor_inertia", "rotor_mass"})
        return MotorParams(**{k: self.number(v, f"{path}.{k}", check="nonnegative") for k, v in d.items()})

    def friction(self, data: Any, path: str) -> FrictionParams:
        if data is None:
            return FrictionParams()
        d = self.mapping(data, path, set(), {"viscous", "coulomb"})
        return FrictionParams(**{k: self.number(v, f"{path}.{k}", check="nonnegative") for k, v in d.items()})

    def joint(self, data: Any, path: str) -> JointParams:
        d = self.mapping(data, path, _KEYS_JOINT - {"motor", "friction"}, {"motor", "friction"})
        jtype = d["type"]
        if jtype not in ("revolute", "prismatic"):
            raise self.fail(f"{path}.type", "'revolute' or 'prismatic'", jtype)
        return JointParams(name=self.string(d["name"], f"{path}.name"), type=jtype,
                           dh=self.dh(d["dh"], f"{path}.dh"),
                           limits=self.limits(d["limits"], f"{path}.limits", jtype == "revolute"),
                           link=self.link(d["link"], f"{path}.link"),
                           motor=self.motor(d.get("motor"), f"{path}.motor"),
                           friction=self.friction(d.get("friction"), f"{path}.friction"))

    def robot(self, data: Any) -> RobotParams:
        d = self.mapping(data, "", {"name", "base_frame", "ee_frame", "gravity", "base_dh", "joints", "ee_dh"},
                         {"home", "hold_damping"})
        joints_data = d["joints"]
        if not isinstance(joints_data, list) or not joints_data:
            raise self.fail("joints", "a non-empty list of joints", joints_data)
        joints = tuple(self.joint(j, f"joints[{i}]") for i, j in enumerate(joints_data))
        for what, names in (("name", [j.name for j in joints]), ("link.name", [j.link.name for j in joints])):
            for i, n in enumerate(names):
                if n in names[:i]:
                    raise self.fail(f"joints[{i}].{what}", "a unique name", n)
        return RobotParams(name=self.string(d["name"], "name"),
                           base_frame=self.string(d["base_frame"], "base_frame"),
                           ee_frame=self.string(d["ee_frame"], "ee_frame"),
                           gravity=self.vector3(d["gravity"], "gravity"),
                           base_dh=self.dh(d["base_dh"], "base_dh"),
                           joints=joints,
                           ee_dh=self.dh(d["ee_dh"], "ee_dh"),
                           source=self.source,
                           home=self.home(d.get("home"), joints),
                           hold_damping=self.hold_damping(d.get("hold_damping"), joints))

    def hold_damping(self, value: Any, joints: tuple) -> "tuple[float, ...] | None":
        """The optional hold damping: one finite number >= 0 per joint."""
        if value is None:
            return None
        if not isinstance(value, (list, tuple)) or len(value) != len(joints):
            raise self.fail("hold_damping", f"a list of {len(joints)} numbers (one per joint)", value)
        d = tuple(self.number(x, f"hold_damping[{i}]") for i, x in enumerate(value))
        for i, x in enumerate(d):
            if not x >= 0.0:
                raise self.fail(f"hold_damping[{i}]", "a damping >= 0", x)
        return d

    def home(self, value: Any, joints: tuple) -> "tuple[float, ...] | None":
        """The optional rest pose: one number per joint, inside its limits."""
        if value is None:
            return None
        if not isinstance(value, (list, tuple)) or len(value) != len(joints):
            raise self.fail("home", f"a list of {len(joints)} numbers (one per joint)", value)
        q = tuple(self.number(x, f"home[{i}]", angle=j.type == "revolute") for i, (x, j) in enumerate(zip(value, joints)))
        for i, (x, j) in enumerate(zip(q, joints)):
            if not j.limits.lower <= x <= j.limits.upper:
                raise self.fail(f"home[{i}]", f"a position of {j.name} inside [{j.limits.lower:g}, {j.limits.upper:g}]", x)
        return q
