"""Operational-space motion laws: the report's sections 5.3 and 5.4.

On the report's arm the operational space is the end-effector position x_e in
R^3 [m, base frame] (3 DOF); J_A is the 3x3 position block of the analytical
Jacobian, which equals the geometric J_P (see task.py). On any other arm:
the task_axes components of x_e, a null-space posture term when the arm is
redundant, and, on an arm of n >= 6 joints, optionally the orientation
(orientation_desired, gains orientation_kp, orientation_kd): the task is then
[p; orientation], J = [S J_P; J_O] with the geometric J_O, and the
orientation error the quaternion error e_O of Siciliano eq. 3.91 (task.py).
"""
from __future__ import annotations

import numpy as np

from rrp3_ros import validation as v
from ..trajectory import components
from .base import LawOutput, Measurement
from .task import TaskSpaceLaw, axis_values, clip_effort, mat_vec


class _TaskGainsLaw(TaskSpaceLaw):
    """A task-space law with per-axis gains kp, kd, an x_desired set-point and an
    optional orientation task (orientation_desired: 9 numbers row-major, a
    rotation matrix, or empty for a position task; gains orientation_kp,
    orientation_kd per base-frame axis of the rotation, 3 values or one).
    R_d is a set-point: trajectory_duration and /controller/position_reference
    move the position only."""

    parameters = ('kp', 'kd', 'x_desired', 'orientation_desired', 'orientation_kp',
                  'orientation_kd') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, kp, kd, x_desired=None, reference=None, orientation_desired=(),
                 orientation_kp=0.0, orientation_kd=0.0, **task) -> None:
        R = (v.rotation('orientation_desired', orientation_desired)
             if np.size(orientation_desired) else None)
        super().__init__(robot, reference, x_desired, orientation=R, **task)
        self.kp = self._gains('kp', kp)
        self.kd = self._gains('kd', kd)
        self.orientation_kp = axis_values('orientation_kp', orientation_kp)
        self.orientation_kd = axis_values('orientation_kd', orientation_kd)
        self._kp, self._kd = self.kp.tolist(), self.kd.tolist()


class OperationalPDGravity(_TaskGainsLaw):
    """PD control with gravity compensation in the operational space (report 5.3).

    u = g(q) + J_A^T(q) K_P x~ - J_A^T(q) K_D J_A(q) q',  x~ = x_d - x_e
    (Siciliano et al. eq. 8.110).

    K_P [N/m], K_D [N s/m]: diagonal, per base-frame axis. With K_P, K_D > 0
    and J_A non-singular the set-point x_d is asymptotically stable (Lyapunov,
    sec. 8.6.1). At an equilibrium J_A^T K_P x~ = 0, so a reachable x_d is
    reached exactly (gravity is compensated, no integral action is needed);
    for an unreachable x_d the arm stops where J_A^T K_P x~ = 0 (a joint stop
    or the singular boundary of the workspace) with x~ != 0. Efforts are
    clipped to the effort limits. A moving reference is used as a moving
    set-point (eq. 8.110 has no feed-forward).


    Any other arm (task.py): the task_axes rows; with orientation_desired
    (n >= 6) also u += J_O^T (K_Po e_O - K_Do omega), omega = J_O q' (the
    quaternion error e_O, Siciliano eq. 3.91; K_Po [N m], K_Do [N m s]); on a
    redundant arm (n > k) the posture term
    (I - J^T J^+T) (K_Pn (q_rest - q) - K_Dn q') [N m | N], J the task rows.
    """

    name = 'operational_pd_gravity'

    def compute(self, m: Measurement) -> LawOutput:
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, _ = self._task_state(m)
        e = [a - b for a, b in zip(x_d, x)]
        if self.R_task is None:
            u = self._pd_gravity(q, qd, J, e, self._kp, self._kd)
            return LawOutput(u, *self._published(x_d, x, e))
        J_O, w, _, e_O, R_e = self._orientation_rows(q, qd)
        u = self._pd_gravity(q, qd, J, e, self._kp, self._kd,
                             (J_O, self.orientation_kp * e_O - self.orientation_kd * w))
        return LawOutput(u, *self._published(x_d, x, e, R_e))


class OperationalInverseDynamics(_TaskGainsLaw):
    """Inverse dynamics control in the operational space (report 5.4).

    u = B(q) y + C(q, q') q' + F(q') + g(q),
    y = J_A^-1(q) (x''_d + K_D x~' + K_P x~ - J_A'(q, q') q')
    (Siciliano et al. eqs. 8.57 and 8.114), x~ = x_d - x_e.

    With an exact model the error obeys x~'' + K_D x~' + K_P x~ = 0:
    K_P = w^2 [1/s^2], K_D = 2 zeta w [1/s], per base-frame axis. The
    reference may be a constant, a task-space quintic or a topic stream (its
    velocity and acceleration are fed forward). J_A^-1 is the damped inverse
    of task.robust_solve near singularities, so y stays bounded at the
    workspace boundary: an unreachable x_d (the node warns) leaves a steady
    error that does not go to zero, with bounded, clipped efforts.


    Any other arm (task.py): the task_axes rows and, with orientation_desired
    (n >= 6), the rows omega' = K_Po e_O - K_Do omega - J_O' q' (K_Po [1/s^2],
    K_Do [1/s]); on a redundant arm (n > k) the dynamically consistent
    y = J# (a_task - J' q') + (I - J# J) (K_Pn (q_rest - q) - K_Dn q'),
    J# = B^-1 J^T (J B^-1 J^T)^-1 (damped near singularities; K_Pn [1/s^2],
    K_Dn [1/s]): the posture moves only in the null space of the task.
    """

    name = 'operational_inverse_dynamics'

    def compute(self, m: Measurement) -> LawOutput:
        x_d, xd_d, xdd_d = components(self.reference, m.t)
        q, qd, x, J, bias = self._task_state(m)
        kp, kd = self._kp, self._kd
        e = [a - b for a, b in zip(x_d, x)]
        v = mat_vec(J, qd)
        b = [xdd_d[i] + kd[i] * (xd_d[i] - v[i]) + kp[i] * e[i] - bias[i] for i in range(3)]
        if self.R_task is None:
            y = self._solve(q, qd, J, b)
            R_e = None
        else:
            J_O, w, bias_O, e_O, R_e = self._orientation_rows(q, qd)
            y = self._solve(q, qd, J, b, (J_O, self.orientation_kp * e_O
                                          - self.orientation_kd * w - bias_O))
        u = self._dynamics(q, qd, y)
        return LawOutput(clip_effort(self.robot, u), *self._published(x_d, x, e, R_e))
