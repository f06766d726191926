"""Compliance control: the report's section 5.5 (Siciliano et al. sec. 9.2)."""
from __future__ import annotations

import math

import numpy as np

from rrp3_description import RepresentationSingularityError

from rrp3_ros import validation as v
from ..trajectory import components
from .base import LawOutput, Measurement
from .task import TaskSpaceLaw, mat_mat, mat_vec

MODES = ('passive', 'active')
IDENTITY = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def desired_frame_jacobian(robot, q, x_d, R_d) -> np.ndarray:
    """The report's J_Ad(q, x~) (its eq. 33 and the 5.5 listing), 6 x 3.

    J_Ad = T_A^-1(phi_d,e) diag(R_d^T, R_d^T) J(q), with T_A = diag(I, T(phi))
    and phi_d,e = (phi, gamma) the ZYZ angles of R^d_e = R_d^T R_e, built as the
    listing does: T_D_e = [R_d^T R_e, R_d^T (o_e - o_d)], phi = atan2(r23, r13),
    gamma = acos(r33). Then x~' = -J_Ad q' for x~ = -[o^d_d,e; phi_d,e]
    (Siciliano eq. 9.9). Its position block is R_d^T J_P whatever phi_d,e is;
    the laws use only that block, so this 6 x 3 matrix exists for reference
    and tests. Raises RepresentationSingularityError where sin(gamma) = 0.
    """
    R_d = np.asarray(R_d, dtype=float)
    T_e = robot.fk(q)
    R_de = R_d.T @ T_e[:3, :3]
    phi = math.atan2(R_de[1, 2], R_de[0, 2])
    gamma = math.acos(max(-1.0, min(1.0, R_de[2, 2])))
    sg = math.sin(gamma)
    if abs(sg) < 1e-9:
        raise RepresentationSingularityError(
            f'T(phi_d,e) is singular: sin(gamma) = {sg:.3g}; J_Ad has no orientation rows here')
    T_zyz = np.array([[0.0, -math.sin(phi), math.cos(phi) * sg],
                      [0.0, math.cos(phi), math.sin(phi) * sg],
                      [1.0, 0.0, math.cos(gamma)]])
    J = robot.jacobian(q)
    rot = np.vstack([R_d.T @ J[:3], R_d.T @ J[3:]])
    return np.vstack([rot[:3], np.linalg.solve(T_zyz, rot[3:])])


class Compliance(TaskSpaceLaw):
    """Compliance control, passive or active (report 5.5, Siciliano sec. 9.2).

    passive: the operational-space PD + gravity law (eq. 8.110) in contact:
        u = g(q) + J_P^T (K_P x~ - K_D J_P q'),  x~ = x_d - x_e  (base frame).
      The environment (stiffness K, rest position x_r) and K_P act as springs
      in series; at rest K_P x~ + f = 0 with f = K (x_r - x_e) along the
      wall's normal n, so along n
        x_e = (K_P + K)^-1 (K_P x_d + K x_r)     (Siciliano eq. 9.3, 3-D form
      (K_P + K n n^T) x_e = K_P x_d + K n n^T x_r), and x_e = x_d in the plane.
    active: the same law written in the desired frame (Siciliano eqs. 9.9-9.11):
        u = g(q) + J_Ad^T (K_P x~ - K_D J_Ad q'),
        J_Ad = R_d^T J_P   (the 3x3 position block of the report's
                            J_Ad = T_A^-1(phi_d,e) diag(R_d^T, R_d^T) J(q)),
        x~ = -o^d_d,e = R_d^T (x_d - x_e)   (the error in the desired frame).
      K_P, K_D are stiffness and damping along the axes of the desired frame
      R_d (orientation_desired): the base-frame stiffness is R_d K_P R_d^T,
      and the equilibrium is the one above with K_P -> R_d K_P R_d^T. With
      R_d = I, active and passive coincide.

    K_P [N/m], K_D [N s/m], per axis (base frame for passive, desired frame for
    active); R_d: a rotation matrix, 9 numbers row-major. The error left at rest
    lies along the direction in which the wall acts (the report's observation)
    when that direction is a principal axis of the stiffness.

    Any other arm (task.py): task_axes picks rows of J_P (passive: base axes)
    or of J_Ad = R_d^T J_P (active: desired-frame axes); a redundant arm adds
    the posture term (I - J^T J^+T) (K_Pn (q_rest - q) - K_Dn q'). R_d here is
    the compliance frame (orientation_desired must be 9 numbers): the law has
    no orientation task. ~/state: the task_axes components of the base-frame
    x_d, x_e and x_d - x_e.
    """

    name = 'compliance'
    parameters = ('kp', 'kd', 'compliance_mode', 'orientation_desired',
                  'x_desired') + TaskSpaceLaw.task_parameters

    def __init__(self, robot, kp, kd, compliance_mode='passive', orientation_desired=IDENTITY,
                 x_desired=None, reference=None, **task) -> None:
        super().__init__(robot, reference, x_desired, **task)
        self.kp = self._gains('kp', kp)
        self.kd = self._gains('kd', kd)
        self.mode = v.choice('compliance_mode', compliance_mode, MODES)
        if not np.size(orientation_desired):
            orientation_desired = IDENTITY       # empty: the base frame (passive = active)
        self.R_d = v.rotation('orientation_desired', orientation_desired)
        self.R_dT = self.R_d.T.copy()
        self._kp, self._kd = self.kp.tolist(), self.kd.tolist()
        self._R_dT = self.R_dT.reshape(-1).tolist()

    def stiffness(self) -> np.ndarray:
        """The base-frame stiffness matrix of the law [N/m] (3x3)."""
        K = np.diag(self.kp)
        return self.R_d @ K @ self.R_dT if self.mode == 'active' else K

    def compute(self, m: Measurement) -> LawOutput:
        x_d = components(self.reference, m.t)[0]
        q, qd, x, J, _ = self._task_state(m)
        e = [a - b for a, b in zip(x_d, x)]
        if self.mode == 'active':      # J_Ad = R_d^T J_P, the error in the desired frame
            u = self._pd_gravity(q, qd, mat_mat(self._R_dT, J), mat_vec(self._R_dT, e),
                                 self._kp, self._kd)
        else:
            u = self._pd_gravity(q, qd, J, e, self._kp, self._kd)
        return LawOutput(u, *self._published(x_d, x, e))
