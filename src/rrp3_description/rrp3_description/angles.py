"""The tiny angle grammar of robot.yaml and exact trigonometry of its constants.

An angle is a YAML number (radians) or a string ``[-|+][k*]pi[/m]`` with
integers k and m, for example ``"pi"``, ``"-pi/2"``, ``"3*pi/4"``.
Nothing else is accepted, and nothing is evaluated.
"""
from __future__ import annotations

import math
import re

__all__ = ["parse_angle", "exact_cos_sin"]

_ANGLE = re.compile(
    r"^\s*(?P<sign>[-+]?)\s*(?:(?P<num>\d+)\s*\*\s*)?pi\s*(?:/\s*(?P<den>\d+))?\s*$"
)


def parse_angle(value: object) -> float:
    """Return the angle in radians; raise ValueError if outside the grammar."""
    if isinstance(value, bool):
        raise ValueError(f"an angle (number or 'k*pi/m'), got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"an angle (number or 'k*pi/m'), got {value!r}")
    m = _ANGLE.match(value)
    if m is None:
        raise ValueError(f"an angle: a number or a string like 'pi', '-pi/2', '3*pi/4', got {value!r}")
    num = int(m["num"]) if m["num"] else 1
    den = int(m["den"]) if m["den"] else 1
    if den == 0:
        raise ValueError(f"an angle with a non-zero divisor, got {value!r}")
    sign = -1.0 if m["sign"] == "-" else 1.0
    return sign * num * math.pi / den


def exact_cos_sin(angle: float) -> tuple[float, float]:
    """cos and sin, exact (0, +-1) when the angle is a multiple of pi/2.

    Keeps constant DH rotations free of 6e-17 residues, so that products of
    them are exact signed permutations.
    """
    k = round(angle / (math.pi / 2))
    if abs(angle - k * (math.pi / 2)) < 1e-12:
        return ((1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0))[k % 4]
    return math.cos(angle), math.sin(angle)
