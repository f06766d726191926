"""The RRP3 plant: the arm's dynamics, integrated with a fixed step.

Pure Python + numpy (no rclpy): the simulator node wraps it, tests and
notebooks use it directly.

Model, per step of h seconds with the effort held constant (zero-order hold):

    B(q) q'' + C(q, q') q' + g(q) + F(q') = sat(tau) + J_P(q)^T f_wall(q, q')

(Siciliano et al. eq. 7.82 with the contact force of sec. 9.1), where sat()
clips each effort to the robot's effort limit, F is the viscous + Coulomb
friction of the robot description, and f_wall the elastic wall's force on the
end-effector (wall.py).

Integrators: classic RK4 (default) or semi-implicit (symplectic) Euler.

Joint limits are hard, inelastic stops: after each step a joint past a limit
is put back on it and its velocity into the limit is removed. Being a
projection, this cannot tunnel, whatever the speed.

Time is an integer count of steps; t = k h with h = step_ns * 1e-9 exactly,
so stamps are exact and runs are bit-reproducible.
"""
from __future__ import annotations

import array
import math
import operator
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .wall import Wall

INTEGRATORS = ('rk4', 'semi_implicit_euler')


class PlantError(ValueError):
    """A plant setting is invalid; the message names it."""


class PlantDiverged(RuntimeError):
    """The integration produced a non-finite state; the plant kept the last finite one."""


@dataclass(frozen=True)
class PlantState:
    """A snapshot of the plant at time t."""

    step: int                 #: number of steps taken
    t: float                  #: s
    q: np.ndarray             #: rad | m
    qd: np.ndarray            #: rad/s | m/s
    effort: np.ndarray        #: N m | N, applied (saturated) over the last step
    contact_force: np.ndarray  #: N, base frame: the wall's force on the end-effector


class Plant:
    """The arm, stepped at a fixed rate with a zero-order-hold effort."""

    def __init__(self, robot, step_ns: int = 1_000_000, integrator: str = 'rk4',
                 wall: Optional[Wall] = None,
                 q0=None, qd0=None) -> None:
        if int(step_ns) <= 0:
            raise PlantError(f'step must be > 0 ns, got {step_ns}')
        if integrator not in INTEGRATORS:
            raise PlantError(f'integrator must be one of {INTEGRATORS}, got {integrator!r}')
        self.robot = robot
        self.step_ns = int(step_ns)
        self.h = self.step_ns * 1e-9
        self.integrator = integrator
        self.wall = wall
        self._lo = np.asarray(robot.lower, dtype=float)
        self._hi = np.asarray(robot.upper, dtype=float)
        self._limit = np.asarray(robot.effort_limit, dtype=float)
        n = len(self._lo)
        q0 = np.zeros(n) if q0 is None else np.asarray(q0, dtype=float)
        qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, dtype=float)
        for name, v in (('initial_positions', q0), ('initial_velocities', qd0)):
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise PlantError(f'{name} must be {n} finite numbers, got {v.tolist()}')
        bad = [i for i in range(n) if not self._lo[i] <= q0[i] <= self._hi[i]]
        if bad:
            i = bad[0]
            raise PlantError(
                f'initial_positions[{i}] = {q0[i]} is outside the limits of '
                f'{robot.joint_names[i]} [{self._lo[i]}, {self._hi[i]}]')
        self._n = n
        self._lo_list, self._hi_list, self._limit_list = self._lo.tolist(), self._hi.tolist(), self._limit.tolist()
        self._fd = robot.kernel('forward_dynamics')
        self._fd_f = robot.kernel('forward_dynamics', 3)
        self._ee_velocity = robot.kernel('ee_velocity')
        # RK4 as one generated kernel (C for the packaged robot), with and without the wall.
        self._rk4 = robot.kernel('rk4_step')
        self._rk4_wall = robot.kernel('rk4_step_wall')
        self._h = [self.h]
        self._wall_key = self._wall_components = None
        # The state is kept as lists of floats (what the step computes on);
        # q, qd, effort and contact_force give it as arrays.
        self._q, self._qd = q0.tolist(), qd0.tolist()
        self.k = 0
        self._u = [0.0] * n
        self._no_contact = np.zeros(3)
        self._no_contact.flags.writeable = False    # shared by every step without contact
        self._contact: Optional[tuple] = None       # the wall's force at (q, qd), or None
        self._contact_wall = None                   # the wall it was computed with
        self._update_contact()

    # -- the state as arrays ---------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """rad | m, joint order (a new array)."""
        return np.array(self._q)

    @property
    def qd(self) -> np.ndarray:
        """rad/s | m/s (a new array)."""
        return np.array(self._qd)

    @property
    def effort(self) -> np.ndarray:
        """N m | N: the saturated effort applied over the last step (a new array)."""
        return np.array(self._u)

    @property
    def contact_force(self) -> np.ndarray:
        """N, base frame: the wall's force on the end-effector (zeros without contact)."""
        return self._no_contact if self._contact is None else np.array(self._contact)

    def components(self) -> tuple:
        """(q, qd, effort, contact force or None) as lists / a tuple of floats:
        the state without arrays, for a caller that works on floats. Not to be modified."""
        return self._q, self._qd, self._u, self._contact

    # -- the model -------------------------------------------------------
    # The step runs on Python floats (lists of components) and the robot's
    # one-state kernels: for 3 joints a float operation is ~20x cheaper than
    # a numpy call on a (3,) array; an RK4 step is one kernel call
    # (kernels.rk4_step / rk4_step_wall: the four stages, the wall's force in
    # each). The public methods take and return arrays.
    def saturate(self, tau) -> np.ndarray:
        """Clip each effort to the robot's effort limit [N m | N]."""
        return np.clip(tau, -self._limit, self._limit)

    def wall_force(self, q: np.ndarray, qd: np.ndarray) -> Optional[np.ndarray]:
        """The wall's force on the end-effector at (q, q'), or None without contact."""
        f = self._wall_force(list(map(float, q)), list(map(float, qd)))
        return None if f is None else np.array(f)

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q'' of the model above, for an already saturated tau."""
        return np.array(self._acc(list(map(float, q)), list(map(float, qd)), list(map(float, tau))))

    def _wall_force(self, q: list, qd: list) -> Optional[tuple]:
        if self.wall is None:
            return None
        pv = self._ee_velocity(q, qd)           # p (3), J_P qd (3)
        return self.wall.force_components(pv[:3], pv[3:])

    def _acc(self, q: list, qd: list, u: list) -> tuple:
        f = self._wall_force(q, qd)
        return self._fd(q, qd, u) if f is None else self._fd_f(q, qd, u, list(f))

    def _wall_group(self) -> list:
        """The wall as rk4_step_wall's input group (kernels.WALL_COMPONENTS), per wall."""
        w = self.wall
        if self._wall_key is not w:
            self._wall_key = w
            self._wall_components = [*w.point, *w.normal, float(w.stiffness), float(w.damping)]
        return self._wall_components

    def _first_acc(self, q: list, qd: list, u: list) -> tuple:
        """_acc at the current state: the wall's force there was computed at the
        end of the last step (contact_force), with this wall; it is not computed again."""
        if self._contact_wall is not self.wall:
            return self._acc(q, qd, u)
        f = self._contact
        return self._fd(q, qd, u) if f is None else self._fd_f(q, qd, u, list(f))

    # -- stepping --------------------------------------------------------
    def step(self, tau) -> None:
        """Advance one step with the effort tau held (zero-order hold).

        Raises PlantDiverged, keeping the last finite state, if the result is
        not finite.
        """
        tau = (tau.tolist() if isinstance(tau, np.ndarray)
               or (type(tau) is array.array and tau.typecode == 'd')     # floats already
               else [float(t) for t in tau])
        # clip to the effort limit; NaN passes through and is caught below
        u = [t if t != t else (m if t > m else (-m if t < -m else t))
             for t, m in zip(tau, self._limit_list, strict=True)]
        q, qd, h = self._q, self._qd, self.h
        n = self._n
        if self.integrator == 'rk4':
            # Classic RK4 (kernels.rk4_step): the four stages in one kernel call.
            out = (self._rk4(q, qd, u, self._h) if self.wall is None
                   else self._rk4_wall(q, qd, u, self._h, self._wall_group()))
            qn, vn = list(out[:n]), list(out[n:])
        else:
            a = self._first_acc(q, qd, u)
            vn = [v + h * b for v, b in zip(qd, a)]
            qn = [x + h * v for x, v in zip(q, vn)]
        if not all(map(math.isfinite, qn + vn)):
            raise PlantDiverged(
                f'non-finite state after step {self.k + 1} (t = {(self.k + 1) * h:.6f} s) '
                f'from q = {q}, qd = {qd}, effort = {u}')
        self._stop(qn, vn)
        self._q, self._qd, self._u = qn, vn, u
        self.k += 1
        self._contact, self._contact_wall = self._wall_force(qn, vn), self.wall

    def _stop(self, q: list, qd: list) -> None:
        """Inelastic joint stops, in place: project q onto the limits."""
        lo, hi = self._lo_list, self._hi_list
        if all(map(operator.le, lo, q)) and all(map(operator.le, q, hi)):
            return                          # inside the limits (the usual case)
        for i in range(len(q)):
            if q[i] < lo[i]:
                q[i] = lo[i]
                if qd[i] < 0.0:
                    qd[i] = 0.0
            elif q[i] > hi[i]:
                q[i] = hi[i]
                if qd[i] > 0.0:
                    qd[i] = 0.0

    def _update_contact(self) -> None:
        self._contact, self._contact_wall = self._wall_force(self._q, self._qd), self.wall

    # -- reading ---------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulation time [s]."""
        return self.k * self.h

    @property
    def t_ns(self) -> int:
        """Simulation time [ns], exact."""
        return self.k * self.step_ns

    def state(self) -> PlantState:
        return PlantState(self.k, self.t, self.q.copy(), self.qd.copy(),
                          self.effort.copy(), self.contact_force.copy())

    def total_energy(self) -> float:
        """K + U of the arm [J] (the wall's spring energy excluded)."""
        return float(self.robot.total_energy(self.q, self.qd))


def step_ns_for_rate(rate_hz: float) -> int:
    """The integer step [ns] of a rate [Hz]; 1000 Hz gives exactly 1e6 ns."""
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise PlantError(f'rate must be a finite number > 0 Hz, got {rate_hz}')
    return max(1, int(round(1e9 / rate_hz)))
