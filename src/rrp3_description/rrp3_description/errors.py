"""Exception classes of the rrp3_description library."""
from __future__ import annotations

__all__ = ["RobotDescriptionError", "UnreachableError", "RepresentationSingularityError"]


class RobotDescriptionError(ValueError):
    """A robot parameter file is malformed.

    The message names the file, the field path (for example
    ``joints[1].link.mass``) and what was expected.
    """


class UnreachableError(ValueError):
    """No joint configuration inside the joint limits reaches the requested point.

    The message says why (height out of range, prismatic stroke exceeded, ...).
    """


class RepresentationSingularityError(ValueError):
    """The ZYZ Euler-angle representation is singular (sin(theta) = 0).

    Raised by the analytical Jacobian, whose T(phi)^-1 (Siciliano eq. 3.64)
    does not exist there.
    """
