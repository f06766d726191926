"""Operational-space motion laws: the report's sections 5.3 and 5.4.

The operational space is the end-effector position x_e in R^3 [m, base frame]
(3 DOF arm); J_A is the 3x3 position block of the analytical Jacobian, which
equals the geometric J_P (see task.py).
"""
from __future__ import annotations

from ..trajectory import components
from .base import LawOutput, Measurement
from .task import TaskSpaceLaw, clip_effort, diagonal_gains, mat_vec, solve_components


class _TaskGainsLaw(TaskSpaceLaw):
    """A task-space law with per-axis gains kp, kd and an x_desired set-point."""

    parameters = ('kp', 'kd', 'x_desired')

    def __init__(self, robot, kp, kd, x_desired=None, reference=None) -> None:
        super().__init__(robot, reference, x_desired)
        self.kp = diagonal_gains('kp', kp)
        self.kd = diagonal_gains('kd', kd)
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
    """

    name = 'operational_pd_gravity'

    def compute(self, m: Measurement) -> LawOutput:
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, _ = self._task_state(m)
        e = [a - b for a, b in zip(x_d, x)]
        u = self._pd_gravity(q, qd, J, e, self._kp, self._kd)
        return LawOutput(u, x_d, x, e)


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
    """

    name = 'operational_inverse_dynamics'

    def compute(self, m: Measurement) -> LawOutput:
        x_d, xd_d, xdd_d = components(self.reference, m.t)
        q, qd, x, J, bias = self._task_state(m)
        kp, kd = self._kp, self._kd
        e = [a - b for a, b in zip(x_d, x)]
        v = mat_vec(J, qd)
        y = solve_components(J, [xdd_d[i] + kd[i] * (xd_d[i] - v[i]) + kp[i] * e[i] - bias[i]
                                 for i in range(3)])
        u = self._dynamics(q, qd, y)
        return LawOutput(clip_effort(self.robot, u), x_d, x, e)
