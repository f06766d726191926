"""What every control law is: a small pure class, state and reference in, effort out."""
from __future__ import annotations

import abc
from typing import Callable, ClassVar, NamedTuple, Optional, Sequence

import numpy as np

from ..trajectory import Constant

#: t [s] -> (x_d, xd_d, xdd_d): a reference in the law's space.
Reference = Callable[[float], tuple]

JOINT = 'joint'
TASK = 'task'


# Measurement and LawOutput are immutable named tuples rather than frozen
# dataclasses: one of each is made per control step, and a frozen dataclass's
# __init__ (object.__setattr__ per field) costs several times a tuple's.
class Measurement(NamedTuple):
    """What a law sees at one instant."""

    t: float                         #: s (the JointState stamp)
    q: Sequence[float]               #: rad | m: a list of floats (from the core) or an array
    qd: Sequence[float]              #: rad/s | m/s, likewise
    force: Optional[Sequence[float]] = None
    """N, base frame: the force the environment exerts ON the end-effector
    (/ft_sensor/wrench; 3 floats, an array or a tuple), or None when no
    measurement has arrived."""


def floats(x) -> list:
    """A Measurement's q or qd as a list of floats: the list itself (what the
    controller core passes; a law does not change it), or an array's tolist()."""
    return x if type(x) is list else (x.tolist() if hasattr(x, 'tolist') else [float(v) for v in x])


class LawOutput(NamedTuple):
    """A law's effort and the quantities it regulated, for ~/state.

    Each field is a sequence of floats: a list or tuple (what the laws, which
    run on floats, return) or a numpy array.
    """

    effort: Sequence[float]          #: N m | N, per joint
    reference: Sequence[float]
    measurement: Sequence[float]
    error: Sequence[float]           #: reference - measurement
    force_desired: Optional[Sequence[float]] = None   #: N, base frame, sensor convention
    force_measured: Optional[Sequence[float]] = None
    parameter_estimate: Optional[Sequence[float]] = None   #: adaptive laws: the estimate pi^


class ControlLaw(abc.ABC):
    """A control law. Subclasses set the class attributes and implement compute().

    ``parameters`` names the node parameters the law reads; the node validates
    them and passes them to __init__ as keyword arguments.
    """

    name: ClassVar[str]
    space: ClassVar[str]               #: JOINT or TASK: the space of the reference
    parameters: ClassVar[tuple[str, ...]]
    needs_force: ClassVar[bool] = False

    def __init__(self, robot, reference: Reference | None = None) -> None:
        self.robot = robot
        self.reference: Reference = reference or Constant(np.zeros(3))

    @classmethod
    def unsupported(cls, robot) -> Optional[str]:
        """Why this law cannot run on ``robot`` (e.g. "a 3-D position task needs
        at least 3 joints"), or None when it can. The controller refuses such a
        law at start with this reason. The base law runs on any serial arm."""
        return None

    def set_reference(self, reference: Reference) -> None:
        """Replace the reference (a callable t -> (x_d, xd_d, xdd_d))."""
        self.reference = reference

    def reset(self) -> None:
        """Forget internal state (integrators); stateless laws do nothing."""

    def take_state(self, old: 'ControlLaw') -> None:
        """Carry over internal state (integrators) from the law this one replaces
        after a parameter change; stateless laws do nothing."""

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """The regulated quantity at the joint position q, in the law's space
        (joint laws: q itself; task laws: the end-effector position)."""
        return q

    def check_target(self, target) -> Optional[str]:
        """A warning text if the target cannot be reached, else None."""
        return None

    @abc.abstractmethod
    def compute(self, m: Measurement) -> LawOutput:
        """The effort for the measurement m."""
