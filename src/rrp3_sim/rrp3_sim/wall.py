"""The elastic wall: a unilateral spring-damper plane (Siciliano et al. 9.1).

The wall is the half-space behind a plane through ``point`` with unit normal
``normal``. The normal points OUT of the wall, into the free side where the
arm works. With the end-effector at p (base frame) the penetration is

    delta = (point - p) . normal        [m], > 0 inside the wall

and the force the wall exerts on the end-effector is

    f = max(0, K delta - D (v . normal)) normal    [N], base frame

while delta > 0, and zero otherwise: it pushes only while penetrated and never
pulls (a fast retreat does not make the damper stick). This is the force that
/ft_sensor/wrench reports.

Stability (explicit integration at step h): the contact adds a mode of
frequency w = sqrt(K / m_n), with m_n the arm's effective mass along the
normal. RK4 is stable for w h < 2.78, semi-implicit Euler for w h < 2, i.e.
K < (2.78 / h)^2 m_n. At 1 kHz and m_n ~ 1 kg that is ~7.7e6 N/m; the
default 2000 N/m is three orders of magnitude inside it, and it is the
controllers' sampled loops, not the integrator, that bound the usable K.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


class WallError(ValueError):
    """A wall parameter is invalid; the message names it."""


@dataclass(frozen=True)
class Wall:
    """An elastic plane. Lengths in m, stiffness in N/m, damping in N s/m."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]
    stiffness: float
    damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ('point', 'normal'):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(float(x)) for x in v):
                raise WallError(f'wall.{name} must be 3 finite numbers, got {list(v)}')
        n = math.sqrt(sum(float(x) ** 2 for x in self.normal))
        if n < 1e-9:
            raise WallError(f'wall.normal must be non-zero, got {list(self.normal)}')
        if not math.isfinite(self.stiffness) or self.stiffness < 0.0:
            raise WallError(f'wall.stiffness must be finite and >= 0 N/m, got {self.stiffness}')
        if not math.isfinite(self.damping) or self.damping < 0.0:
            raise WallError(f'wall.damping must be finite and >= 0 N s/m, got {self.damping}')
        # Store the unit normal.
        object.__setattr__(self, 'normal', tuple(float(x) / n for x in self.normal))
        object.__setattr__(self, 'point', tuple(float(x) for x in self.point))

    @property
    def n(self) -> np.ndarray:
        """The unit normal (out of the wall), base frame."""
        return np.array(self.normal)

    def penetration(self, p: np.ndarray) -> float:
        """Depth of the point p inside the wall [m]; negative when outside."""
        n, c = self.normal, self.point
        return (c[0] - p[0]) * n[0] + (c[1] - p[1]) * n[1] + (c[2] - p[2]) * n[2]

    def force(self, p: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """Force on the end-effector [N, base frame], or None when not in contact.

        p, v: end-effector position [m] and linear velocity [m/s], base frame.
        """
        f = self.force_components(p, v)
        return None if f is None else np.array(f)

    def force_components(self, p, v) -> tuple[float, float, float] | None:
        """:meth:`force` as a tuple of 3 floats (p, v: any 3 numbers), or None."""
        delta = self.penetration(p)
        if delta <= 0.0:
            return None
        n = self.normal
        vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2]
        mag = self.stiffness * delta - self.damping * vn
        if mag <= 0.0:
            return None
        return (mag * n[0], mag * n[1], mag * n[2])
