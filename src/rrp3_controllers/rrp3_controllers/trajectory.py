"""Reference generators: constant set-points and quintic point-to-point moves.

A reference is a callable t -> (x_d, xd_d, xdd_d) of three arrays, in joint
space (rad | m) or task space (m, base frame) alike.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Constant:
    """A set-point held for ever: zero velocity and acceleration."""

    value: np.ndarray

    def __call__(self, t: float):
        z = np.zeros_like(self.value)
        return self.value, z, z


@dataclass(frozen=True)
class Quintic:
    """A rest-to-rest quintic from start (at t0) to goal (at t0 + duration).

    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = (t - t0) / T, which has zero
    velocity and acceleration at both ends (Siciliano et al. sec. 4.2.1).
    Before t0 it holds start; after t0 + T it holds goal.
    """

    start: np.ndarray
    goal: np.ndarray
    t0: float
    duration: float

    def __call__(self, t: float):
        T = self.duration
        d = self.goal - self.start
        tau = (t - self.t0) / T
        if tau <= 0.0:
            z = np.zeros_like(d)
            return self.start, z, z
        if tau >= 1.0:
            z = np.zeros_like(d)
            return self.goal, z, z
        t2 = tau * tau
        s = t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2)
        sd = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / T
        sdd = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T * T)
        return self.start + s * d, sd * d, sdd * d


def point_to_point(start, goal, t0: float, duration: float):
    """A Quintic from start to goal, or a Constant(goal) step when duration is 0."""
    goal = np.asarray(goal, dtype=float)
    if duration <= 0.0:
        return Constant(goal)
    return Quintic(np.asarray(start, dtype=float), goal, float(t0), float(duration))
