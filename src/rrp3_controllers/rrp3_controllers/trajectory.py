"""Reference generators: constant set-points and quintic point-to-point moves.

A reference is a callable t -> (x_d, xd_d, xdd_d) of three arrays, in joint
space (rad | m) or task space (m, base frame) alike. The generators here also
have ``components(t)``: the same three vectors as tuples of floats, for the
laws that run on Python floats (see :func:`components`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _frozen(a) -> np.ndarray:
    """A read-only float copy of a."""
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def _set(obj, **fields) -> None:
    """Set derived fields on a frozen dataclass (in __post_init__)."""
    for k, v in fields.items():
        object.__setattr__(obj, k, v)


def components(reference, t: float) -> tuple:
    """reference(t) as three tuples of floats: the generator's own
    ``components`` when it has one, else converted from its arrays."""
    f = getattr(reference, 'components', None)
    if f is not None:
        return f(t)
    return tuple(tuple(np.asarray(a, dtype=float).tolist()) for a in reference(t))


@dataclass(frozen=True)
class Constant:
    """A set-point held for ever: zero velocity and acceleration."""

    value: np.ndarray

    def __post_init__(self) -> None:
        # Built once, read-only: a law called at 1 kHz gets the same arrays
        # every time and cannot change them by accident.
        v = _frozen(self.value)
        x = tuple(v.tolist())
        z = (0.0,) * len(x)
        _set(self, value=v, _zero=_frozen(np.zeros_like(v)), _components=(x, z, z))

    def __call__(self, t: float):
        return self.value, self._zero, self._zero

    def components(self, t: float) -> tuple:
        return self._components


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

    def __post_init__(self) -> None:
        start, goal = _frozen(self.start), _frozen(self.goal)
        delta = _frozen(goal - start)
        z = (0.0,) * len(delta)
        _set(self, start=start, goal=goal, _delta=delta, _zero=_frozen(np.zeros_like(delta)),
             _start_c=(tuple(start.tolist()), z, z), _goal_c=(tuple(goal.tolist()), z, z),
             _delta_c=tuple(delta.tolist()))

    def _profile(self, t: float):
        """(s, s', s'') of the quintic at t, or None outside the move."""
        T = self.duration
        tau = (t - self.t0) / T
        if tau <= 0.0 or tau >= 1.0:
            return None
        t2 = tau * tau
        return (t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2),
                30.0 * t2 * (1.0 - 2.0 * tau + t2) / T,
                60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (T * T))

    def __call__(self, t: float):
        p = self._profile(t)
        if p is None:
            return (self.start if t <= self.t0 else self.goal), self._zero, self._zero
        s, sd, sdd = p
        d = self._delta
        return self.start + s * d, sd * d, sdd * d

    def components(self, t: float) -> tuple:
        p = self._profile(t)
        if p is None:
            return self._start_c if t <= self.t0 else self._goal_c
        s, sd, sdd = p
        d = self._delta_c
        return (tuple([a + s * b for a, b in zip(self._start_c[0], d)]),
                tuple([sd * b for b in d]), tuple([sdd * b for b in d]))


def point_to_point(start, goal, t0: float, duration: float):
    """A Quintic from start to goal, or a Constant(goal) step when duration is 0."""
    goal = np.asarray(goal, dtype=float)
    if duration <= 0.0:
        return Constant(goal)
    return Quintic(np.asarray(start, dtype=float), goal, float(t0), float(duration))
