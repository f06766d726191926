"""Force control: the report's section 5.6 (Siciliano et al. sec. 9.4).

All three schemes share the inner motion loop of Siciliano eqs. 9.50-9.51:

    u = B(q) y + n(q, q') + J^T(q) f_e,
    y = J^-1(q) M_d^-1 (a - M_d J'(q, q') q')

which, with an exact model, turns the arm into M_d x_e'' = a whatever the
contact force (the J^T f_e term cancels it); they differ in the "force" a:

    inner position loop (9.4.1)   a = -K_D x_e' + K_P (x_F - x_e)
    inner velocity loop (9.4.2)   a = -K_D x_e' + K_P K_F (f_d - f_e)
    parallel (9.4.3)              a = -K_D x_e' + K_P (x~ + x_F)

Sign convention (see task.py): the measured force f (Measurement.force, the
/ft_sensor/wrench) and f_desired are the force of the environment ON the
end-effector; the textbook's f_e and f_d are the force of the end-effector on
the environment, so f_e = -f, f_d = -f_desired, and
f_d - f_e = f - f_desired. At a steady state with zero force error the
measured force equals f_desired: pushing into a wall whose outward normal is
n with 10 N means f_desired = 10 n.

Units: M_d [kg], K_D [N s/m], K_P [N/m], K_F [m/N], K_I [m/(N s)]; all
diagonal, per base-frame axis. J is the 3x3 position Jacobian, inverted with
the damped inverse of task.robust_solve near singularities. Any other arm
(task.py): the task_axes rows of these 3-D terms, the damped inverse or, on a
redundant arm, the dynamically consistent J# with the null-space posture
acceleration; the force integrator and f_desired stay 3-D (base frame).
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from rrp3_ros import validation as v
from ..trajectory import components
from .base import LawOutput, Measurement, floats
# inner_motion_loop lives in task.py (the square case of TaskSpaceLaw._inner_motion);
# imported here for the code that took it from force.py.
from .task import TaskSpaceLaw, inner_motion_loop, mat_vec  # noqa: F401

#: Anti-windup: each axis of the integral term K_I int (f_d - f_e) dt, a
#: displacement of x_F, is clamped to +- this [m] (the prismatic stroke is 0.3 m).
INTEGRAL_LIMIT = 0.1
#: Longest time step the integrator takes [s] (a pause is not integrated).
MAX_DT = 0.05


def force_floats(law: str, m: Measurement) -> list:
    """m.force [N, base frame, sensor convention] as a list of floats (what the
    laws compute with); ValueError naming the law if absent."""
    if m.force is None:
        raise ValueError(f'{law} needs a force measurement (Measurement.force)')
    return floats(m.force)


class ForceLaw(TaskSpaceLaw):
    """What the force laws share: f_desired, the force measurement, the inner loop."""

    needs_force = True

    def __init__(self, robot, kp, kd, kf, md, f_desired, x_desired=None,
                 reference=None, **task) -> None:
        super().__init__(robot, reference, x_desired, **task)
        self.kp = self._gains('kp', kp)
        self.kd = self._gains('kd', kd)
        self.kf = self._gains('kf', kf)
        self.md = self._gains('md', md, positive=True, fill=1.0)
        self.f_desired = v.vector('f_desired', f_desired, 3)
        # The laws run on floats (see task.py).
        self._kp, self._kd, self._kf = self.kp.tolist(), self.kd.tolist(), self.kf.tolist()
        self._md, self._fd = self.md.tolist(), tuple(self.f_desired.tolist())

    def set_force_desired(self, f) -> None:
        """f_desired [N, base frame, the sensor's convention]; validated."""
        self.f_desired = v.vector('force reference', f, 3)
        self._fd = tuple(self.f_desired.tolist())

    def _force(self, m: Measurement) -> list:
        return force_floats(self.name, m)

    def _inner(self, q: list, qd: list, J: list, bias: list, a: list, f: list) -> list:
        """u = B y + n + J^T f_e with y = J^-1 (M_d^-1 a - J' q') (eqs. 9.50-9.51),
        on floats (J: 9 numbers row-major, the others 3)."""
        md = self._md
        return self._inner_motion(q, qd, J, bias, [a[i] / md[i] for i in range(3)], f)


class _Integrator:
    """x_I = K_I int (f_d - f_e) dt per axis, clamped to +- INTEGRAL_LIMIT [m]."""

    def __init__(self) -> None:
        self._x = [0.0, 0.0, 0.0]
        self.t: Optional[float] = None

    @property
    def value(self) -> np.ndarray:
        return np.array(self._x)

    def update(self, t: float, ki: list, df: list) -> list:
        """The integral after the force error df [N] held since the last update; floats."""
        if self.t is not None and t > self.t:
            dt = min(t - self.t, MAX_DT)
            lim = INTEGRAL_LIMIT
            self._x = [min(max(x + k * d * dt, -lim), lim) for x, k, d in zip(self._x, ki, df)]
        self.t = t
        return self._x


class ForceInnerPosition(ForceLaw):
    """Force control with an inner position loop (report 5.6.1, Siciliano sec. 9.4.1).

    u = B y + n + J^T f_e,
    y = J^-1 M_d^-1 (-K_D x_e' + K_P (x_F - x_e) - M_d J' q')     (eqs. 9.50-9.52)
    x_F = x_d + C_F(s) (f_d - f_e),  C_F = K_F + K_I / s           (report eq. 34)

    so that M_d x_e'' + K_D x_e' + K_P x_e = K_P x_F. The textbook's x_F is
    C_F (f_d - f_e) alone; here it is offset by x_desired so that in a
    direction with no contact (f_e = 0, f_d = 0) the arm holds x_desired
    instead of the base origin. With a wall of stiffness K, rest position x_r
    and normal n (f = K n n^T (x_r - x_e) the measured force):
      * P (ki = 0): at rest x_e = x_F, so
            (I + K_F K n n^T) x_e = x_d + K_F (K n n^T x_r - f_desired)
        and along n the force error f_desired - f is
            (f_desired.n - K (x_r - x_d).n) / (1 + k_F K)      (non-zero, eq. 9.53);
      * PI (ki > 0, the default): the integrator stops only at f = f_desired:
        zero steady force error; x_e = x_r - f_desired.n / K along n.
    Anti-windup: each axis of K_I int(...) is clamped to +- INTEGRAL_LIMIT m.
    Stable in contact when K_I < (K_D + K_P k_F D)(1 + k_F K) / (M_d K)
    (Routh, D the wall damping); the defaults keep a margin > 4 up to 5000 N/m.
    """

    name = 'force_inner_position'
    parameters = ('kp', 'kd', 'kf', 'ki', 'md', 'f_desired',
                  'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, kp, kd, kf, ki, md, f_desired, x_desired=None,
                 reference=None, **task) -> None:
        super().__init__(robot, kp, kd, kf, md, f_desired, x_desired, reference, **task)
        self.ki = self._gains('ki', ki)
        self._ki = self.ki.tolist()
        self.integrator = _Integrator()

    def reset(self) -> None:
        self.integrator = _Integrator()

    def take_state(self, old) -> None:
        if type(old) is type(self):
            self.integrator = old.integrator

    def _x_force(self, t: float, f: list) -> list:
        """C_F(s) (f_d - f_e) [m], f the measured force [N]."""
        df = [a - b for a, b in zip(f, self._fd)]     # = f_d - f_e (textbook)
        xi = self.integrator.update(t, self._ki, df)
        return [k * d + x for k, d, x in zip(self._kf, df, xi)]

    def compute(self, m: Measurement) -> LawOutput:
        fl = self._force(m)
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, bias = self._task_state(m)
        x_F = [a + b for a, b in zip(x_d, self._x_force(m.t, fl))]
        v, kp, kd = mat_vec(J, qd), self._kp, self._kd
        a = [kp[i] * (x_F[i] - x[i]) - kd[i] * v[i] for i in range(3)]
        u = self._inner(q, qd, J, bias, a, fl)
        return LawOutput(u, *self._published(x_d, x, [a - b for a, b in zip(x_d, x)]),
                         self._fd, fl)


class ParallelForcePosition(ForceInnerPosition):
    """Parallel force/position control (report 5.6.3, Siciliano sec. 9.4.3).

    u = B y + n + J^T f_e                                   (eq. 9.50)
    y = J^-1 M_d^-1 (-K_D x_e' + K_P (x~ + x_F) - M_d J' q'),  x~ = x_d - x_e
    x_F = C_F(s) (f_d - f_e),  C_F = K_F + K_I / s  (PI)     (sec. 9.4.3)

    The position loop and the force loop act in parallel on every axis; the
    integral action makes force regulation dominate: at rest f = f_desired
    along the direction where the environment reacts, and x~ + x_F = 0 in the
    others, where f_d = f_e = 0 gives x_F = 0 and so x_e = x_d. Against a
    frictionless wall with normal n: n.f = n.f_desired and
    (I - n n^T) x_e = (I - n n^T) x_d (x_d's projection on the wall's plane).
    With ki = 0 the force error is the P value of force_inner_position.
    Anti-windup and stability bound as for force_inner_position.
    """

    name = 'parallel_force_position'

    def compute(self, m: Measurement) -> LawOutput:
        fl = self._force(m)
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, bias = self._task_state(m)
        e = [a - b for a, b in zip(x_d, x)]
        x_F, v, kp, kd = self._x_force(m.t, fl), mat_vec(J, qd), self._kp, self._kd
        a = [kp[i] * (e[i] + x_F[i]) - kd[i] * v[i] for i in range(3)]
        u = self._inner(q, qd, J, bias, a, fl)
        return LawOutput(u, *self._published(x_d, x, e), self._fd, fl)


class ForceInnerVelocity(ForceLaw):
    """Force control with an inner velocity loop (report 5.6.2, Siciliano sec. 9.4.2).

    u = B y + n + J^T f_e,
    y = J^-1 M_d^-1 (-K_D x_e' + S K_P K_F (f_d - f_e) + (I - S) K_P (x_d - x_e)
                     - M_d J' q')                                   (eq. 9.56)

    Along the force direction s = f_desired / |f_desired| (S = s s^T) this is
    the textbook's scheme, M_d x_e'' + K_D x_e' = K_P K_F (f_d - f_e)
    (eq. 9.57): the velocity loop integrates the force error, so a
    proportional C_F = K_F gives zero steady force error, f = f_desired.
    The directions orthogonal to f_desired are free directions: there the
    textbook scheme has no position term at all and would keep any drift, so
    the law holds x_desired with the inner position loop, M_d x_e'' + K_D x_e'
    + K_P (x_e - x_d) = 0 (S = 0 when f_desired = 0: it then holds x_desired
    in every direction). In contact with a wall of normal n parallel to
    f_desired: f = f_desired and (I - n n^T) x_e = (I - n n^T) x_d.
    Along n, with wall stiffness K and damping D, the loop is
    M_d s'' + (K_D + K_P k_F D) s' + K_P k_F K s = const: stable for all
    positive gains (second order).
    """

    name = 'force_inner_velocity'
    parameters = ('kp', 'kd', 'kf', 'md', 'f_desired', 'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, kp, kd, kf, md, f_desired, x_desired=None,
                 reference=None, **task) -> None:
        super().__init__(robot, kp, kd, kf, md, f_desired, x_desired, reference, **task)
        self._direction()

    def set_force_desired(self, f) -> None:
        super().set_force_desired(f)
        self._direction()

    def _direction(self) -> None:
        norm = math.sqrt(float(self.f_desired @ self.f_desired))
        self.s = self.f_desired / norm if norm > 1e-12 else np.zeros(3)
        self._s = self.s.tolist()

    def compute(self, m: Measurement) -> LawOutput:
        fl = self._force(m)
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, bias = self._task_state(m)
        e = [a - b for a, b in zip(x_d, x)]
        s, kp, kf, kd, fd = self._s, self._kp, self._kf, self._kd, self._fd
        force_term = [kp[i] * kf[i] * (fl[i] - fd[i]) for i in range(3)]   # K_P K_F (f_d - f_e)
        position_term = [kp[i] * e[i] for i in range(3)]
        sf = s[0] * force_term[0] + s[1] * force_term[1] + s[2] * force_term[2]
        sp = s[0] * position_term[0] + s[1] * position_term[1] + s[2] * position_term[2]
        v = mat_vec(J, qd)
        a = [s[i] * sf + position_term[i] - s[i] * sp - kd[i] * v[i] for i in range(3)]
        u = self._inner(q, qd, J, bias, a, fl)
        return LawOutput(u, *self._published(x_d, x, e), self._fd, fl)
