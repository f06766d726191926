"""Interaction control beyond the report: impedance, admittance and hybrid
force/motion (Siciliano et al. secs. 9.3, 9.4 and 9.7).

Conventions as in force.py: x_e, x_d [m, base frame]; the measured force f
(Measurement.force, /ft_sensor/wrench) is the environment's force ON the
end-effector, so the textbook's h_A (the end-effector's force on the
environment) is -f. All three use the inner motion loop of force.py
(inverse dynamics with the contact force compensated): with an exact model
the end-effector's acceleration is exactly the one asked for.

Against an elastic wall of stiffness K, rest position x_r and normal n,
impedance and admittance come to rest where K_P (x_d - x_e) = -f =
-K n n^T (x_r - x_e), i.e. along n

    x_e = (K_P + K)^-1 (K_P x_d + K x_r)          (springs in series)

and x_e = x_d in the wall's plane (the equilibrium of eq. 9.3's passive compliance).

Any other arm (task.py): the 3-D terms below are computed as on the report's
arm and the task_axes rows kept (y from the damped inverse, or the
dynamically consistent J# with the null-space posture acceleration on a
redundant arm); the contact force is compensated through the full 3 x n J_P^T.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from rrp3_ros import validation as v
from .base import LawOutput, Measurement
from ..trajectory import components
from .force import MAX_DT, force_floats
from .task import TaskSpaceLaw, mat_vec


class Impedance(TaskSpaceLaw):
    """Active impedance control with force measurement (Siciliano et al. sec. 9.3).

    u = B y + n + J^T f_e,
    y = J^-1 (x''_d + M_d^-1 (K_D x~' + K_P x~ - h_A) - J' q'),  x~ = x_d - x_e,

    so that the closed loop is the impedance
        M_d x~'' + K_D x~' + K_P x~ = h_A = -f              (the impedance of sec. 9.3)
    per base-frame axis (f the measured force, sensor convention). In free
    space a step of x_desired gives a second-order response with
    w_n = sqrt(K_P / M_d), zeta = K_D / (2 sqrt(K_P M_d)): overshoot
    exp(-zeta pi / sqrt(1 - zeta^2)), damped period 2 pi / (w_n sqrt(1 - zeta^2)).
    Against a wall of stiffness K: the equilibrium of the module doc; along n
    the loop is M_d s'' + (K_D + D) s' + (K_P + K) s = const (stable for all
    positive gains). M_d [kg], K_D [N s/m], K_P [N/m], per axis.
    """

    name = 'impedance'
    needs_force = True
    parameters = ('md', 'kd', 'kp', 'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, md, kd, kp, x_desired=None, reference=None, **task) -> None:
        super().__init__(robot, reference, x_desired, **task)
        self.md = self._gains('md', md, positive=True, fill=1.0)
        self.kd = self._gains('kd', kd)
        self.kp = self._gains('kp', kp)
        self._md, self._kd, self._kp = self.md.tolist(), self.kd.tolist(), self.kp.tolist()

    def compute(self, m: Measurement) -> LawOutput:
        # On floats, as the force laws (see task.py).
        fl = force_floats(self.name, m)
        x_d, xd_d, xdd_d = components(self.reference, m.t)
        q, qd, x, J, bias = self._task_state(m)
        v, md, kd, kp = mat_vec(J, qd), self._md, self._kd, self._kp
        e = [x_d[i] - x[i] for i in range(3)]
        xdd = [xdd_d[i] + (kd[i] * (xd_d[i] - v[i]) + kp[i] * e[i] + fl[i]) / md[i]
               for i in range(3)]
        u = self._inner_motion(q, qd, J, bias, xdd, fl)
        return LawOutput(u, *self._published(x_d, x, e), None, fl)


class Admittance(TaskSpaceLaw):
    """Admittance control: an impedance filter and an inner motion loop (Siciliano sec. 9.4).

    "Position-based impedance" with inner motion control, the scheme of
    ros2_control's admittance_controller.

    The impedance filter turns the measured force into the compliant frame x_c:
        M_d z'' + K_D z' + K_P z = h_A = -f,   z = x_d - x_c
    integrated at each measurement (semi-implicit Euler over the stamp
    difference, at most MAX_DT), from rest (x_c = x_d). An inner operational
    space motion loop tracks x_c:
        u = B y + n + J^T f_e,
        y = J^-1 (x''_c + K_Dc (x'_c - x'_e) + K_Pc (x_c - x_e) - J' q')
    (kp_inner = K_Pc [1/s^2], kd_inner = K_Dc [1/s]), so x_e -> x_c and the
    rest position against a wall is the impedance's (module doc).
    M_d [kg], K_D [N s/m], K_P [N/m] per base-frame axis.
    """

    name = 'admittance'
    needs_force = True
    parameters = ('md', 'kd', 'kp', 'kp_inner', 'kd_inner',
                  'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, md, kd, kp, kp_inner, kd_inner, x_desired=None,
                 reference=None, **task) -> None:
        super().__init__(robot, reference, x_desired, **task)
        self.md = self._gains('md', md, positive=True, fill=1.0)
        self.kd = self._gains('kd', kd)
        self.kp = self._gains('kp', kp)
        self.kp_inner = self._gains('kp_inner', kp_inner)
        self.kd_inner = self._gains('kd_inner', kd_inner)
        self._md, self._kd, self._kp = self.md.tolist(), self.kd.tolist(), self.kp.tolist()
        self._kp_inner, self._kd_inner = self.kp_inner.tolist(), self.kd_inner.tolist()
        self.reset()

    # The filter state lives in floats (_z, _zd); z and zd show it as arrays.
    @property
    def z(self) -> np.ndarray:
        """x_d - x_c [m, base frame]."""
        return np.array(self._z)

    @property
    def zd(self) -> np.ndarray:
        """Its rate [m/s]."""
        return np.array(self._zd)

    def reset(self) -> None:
        self._z = [0.0, 0.0, 0.0]
        self._zd = [0.0, 0.0, 0.0]
        self.t: Optional[float] = None

    def take_state(self, old) -> None:
        if type(old) is type(self):
            self._z, self._zd, self.t = old._z, old._zd, old.t

    def compute(self, m: Measurement) -> LawOutput:
        # On floats, as the force laws (see task.py).
        fl = force_floats(self.name, m)
        x_d, xd_d, xdd_d = components(self.reference, m.t)
        md, kd, kp, z, zd = self._md, self._kd, self._kp, self._z, self._zd
        zdd = [(-fl[i] - kd[i] * zd[i] - kp[i] * z[i]) / md[i] for i in range(3)]
        if self.t is not None and m.t > self.t:
            dt = min(m.t - self.t, MAX_DT)
            zd = self._zd = [zd[i] + zdd[i] * dt for i in range(3)]
            z = self._z = [z[i] + zd[i] * dt for i in range(3)]
        self.t = m.t
        q, qd, x, J, bias = self._task_state(m)
        v, ki, kdi = mat_vec(J, qd), self._kp_inner, self._kd_inner
        xdd = [(xdd_d[i] - zdd[i]) + kdi[i] * ((xd_d[i] - zd[i]) - v[i])
               + ki[i] * ((x_d[i] - z[i]) - x[i]) for i in range(3)]
        u = self._inner_motion(q, qd, J, bias, xdd, fl)
        return LawOutput(u, *self._published(x_d, x, [x_d[i] - x[i] for i in range(3)]),
                         None, fl)


def unit_normal(constraint: np.ndarray, f_desired: np.ndarray) -> np.ndarray:
    """The unit normal of the constraint frame: constraint_normal normalised, or,
    when it is (0, 0, 0), the direction of f_desired. ParameterValueError if both are zero."""
    for vec in (constraint, f_desired):
        norm = math.sqrt(float(vec @ vec))
        if norm > 1e-12:
            return vec / norm
    raise v.ParameterValueError('constraint_normal is (0, 0, 0) and so is f_desired: give the '
                                'direction of the force-controlled axis')


class HybridForceMotion(TaskSpaceLaw):
    """Hybrid force/motion control in a constraint frame (Siciliano et al. sec. 9.7).

    The compliant-environment case, with one force-controlled axis.

    The constraint frame splits the task space: force is controlled along the
    normal n (constraint_normal, default the direction of f_desired), motion
    in the plane orthogonal to it (P = I - n n^T):

        u = B y + n(q, q') + J^T f_e,  y = J^-1 (a - J' q'),
        a = P (x''_d + K_D (x'_d - x'_e) + K_P (x_d - x_e))
            + n (k_Pf (f - f_desired).n - k_Df x'_e.n)

    With an exact model the two subspaces decouple: in the plane the motion
    error obeys e'' + K_D e' + K_P e = 0 (x_desired's projection and, with
    trajectory_duration > 0, a quintic to it are tracked, velocity and
    acceleration fed forward); along n, against a wall of stiffness K and
    damping D, s'' + (k_Df + k_Pf D) s' + k_Pf K s = const, so at rest
    f.n = f_desired.n exactly (the velocity form of sec. 9.4.2: no model of K
    is needed). K_P [1/s^2], K_D [1/s] per base-frame axis (projected on the
    plane); k_Pf = force_kp [m/(s^2 N)], k_Df = force_kd [1/s].

    Published error: P (x_d - x_e), the motion-subspace error (reference =
    P x_d + n n^T x_e); the force error is in the force fields.
    """

    name = 'hybrid_force_motion'
    needs_force = True
    parameters = ('kp', 'kd', 'force_kp', 'force_kd', 'f_desired', 'constraint_normal',
                  'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, kp, kd, force_kp, force_kd, f_desired, constraint_normal,
                 x_desired=None, reference=None, **task) -> None:
        super().__init__(robot, reference, x_desired, **task)
        self.kp = self._gains('kp', kp)
        self.kd = self._gains('kd', kd)
        self.force_kp = v.scalar('force_kp', force_kp, minimum=0.0)
        self.force_kd = v.scalar('force_kd', force_kd, minimum=0.0)
        self.f_desired = v.vector('f_desired', f_desired, 3)
        self.constraint = v.vector('constraint_normal', constraint_normal, 3)
        self._kp, self._kd, self._fd = self.kp.tolist(), self.kd.tolist(), tuple(self.f_desired.tolist())
        self._constraint_frame(self.f_desired)

    def _constraint_frame(self, f) -> None:
        self.n = unit_normal(self.constraint, f)
        self.P = np.eye(3) - np.outer(self.n, self.n)
        self._n, self._P = self.n.tolist(), self.P.reshape(-1).tolist()

    def set_force_desired(self, f) -> None:
        """f_desired [N, base frame, sensor convention]; the normal follows it
        when constraint_normal is (0, 0, 0)."""
        f = v.vector('force reference', f, 3)
        self._constraint_frame(f)
        self.f_desired = f
        self._fd = tuple(f.tolist())

    def compute(self, m: Measurement) -> LawOutput:
        # On floats, as the force laws (see task.py).
        fl = force_floats(self.name, m)
        x_d, xd_d, xdd_d = components(self.reference, m.t)
        q, qd, x, J, bias = self._task_state(m)
        xd = mat_vec(J, qd)
        n, P, kp, kd, fd = self._n, self._P, self._kp, self._kd, self._fd
        motion = mat_vec(P, [xdd_d[i] + kd[i] * (xd_d[i] - xd[i]) + kp[i] * (x_d[i] - x[i])
                             for i in range(3)])
        force = (self.force_kp * ((fl[0] - fd[0]) * n[0] + (fl[1] - fd[1]) * n[1]
                                  + (fl[2] - fd[2]) * n[2])
                 - self.force_kd * (xd[0] * n[0] + xd[1] * n[1] + xd[2] * n[2]))
        u = self._inner_motion(q, qd, J, bias, [motion[i] + force * n[i] for i in range(3)], fl)
        px, nx = mat_vec(P, x_d), n[0] * x[0] + n[1] * x[1] + n[2] * x[2]
        reference = [px[i] + n[i] * nx for i in range(3)]
        return LawOutput(u, *self._published(reference, x, [reference[i] - x[i] for i in range(3)]),
                         fd, fl)
