"""What the task-space laws share: end-effector kinematics, a singularity-robust
inverse of the Jacobian, the null-space posture term of a redundant arm, and
the reachability check of a target.

The report's arm has 3 DOF, so its operational space is the end-effector
position x in R^3 (m, base frame): of the analytical Jacobian
J_A = [J_P; T(phi)^-1 J_O] (Siciliano eq. 3.66) only the 3x3 position block is
used, and that block is the geometric J_P. Forces are 3-vectors (N, base frame).
That square case (n = 3 joints, task_axes xyz, no orientation) runs on Python
floats, unrolled (solve_components, mat_vec, ...): the report's numbers.

Any other arm (numpy; TaskSpaceLaw._general_pd and _general_solve):

* ``task_axes`` (distinct letters of "xyz", default "xyz") picks the k
  regulated position components, always in x, y, z order ("zx" = "xz"):
  x_desired stays a 3-D point, the law computes its 3-D terms as on the
  report's arm and keeps the rows of task_axes, J = S J_P (k x n, S the
  selection). Gains per task axis: 1 value (every axis), k values (the task
  axes in x, y, z order) or 3 (per base axis x, y, z; the others unused).
  A task of k > n components is refused (ParameterValueError).
* Orientation (the operational laws' ``orientation_desired``, n >= 6): the
  task gets the 3 rows of the geometric J_O, the error is the quaternion
  error e_O = eta_e eps_d - eta_d eps_e - S(eps_d) eps_e (Siciliano eq. 3.91,
  base frame) and the angular velocity omega = J_O q'.
* Damped least squares (Siciliano sec. 3.7.3, Nakamura-Hanafusa variable
  damping): w = sqrt(det(J J^T)) (= |det J| when square, the report's w),
  lambda^2 = LAMBDA_MAX^2 (1 - w / W_DLS)^2 when w < W_DLS, else 0;
  J^+ = J^T (J J^T + lambda^2 I)^-1. (For a 6-D task J J^T mixes rows in m
  and in rad: W_DLS is then a threshold on that mixed w.)
* Redundancy (n > k), the null-space posture term toward ``q_rest`` (empty =
  Robot.home) with per-joint gains K_Pn = ``posture_kp``, K_Dn = ``posture_kd``
  (n values or one):
    - PD + gravity laws (the kinematic view, Siciliano sec. 3.5.1):
      u = g + J^T F + (I - J^T J^+T) (K_Pn (q_rest - q) - K_Dn q'), with J^+
      the damped pseudo-inverse: the posture torque has no component that the
      task force F "sees" (J^+T (I - J^T J^+T) = 0 away from damping).
    - inverse-dynamics laws (the dynamically consistent inverse):
      J# = B^-1 J^T (J B^-1 J^T + lambda^2 I)^-1 and
      y = J# (a_task - J' q') + (I - J# J) y0,  y0 = K_Pn (q_rest - q) - K_Dn q',
      so that J y = a_task - J' q' exactly (J (I - J# J) = 0 for lambda = 0):
      the posture acceleration does not disturb the task. Near a singularity
      the damping acts in the metric of J B^-1 J^T (lambda^2 in its units).
  With n = k there is no null space and the posture gains are unused.
* ControllerState for these tasks: reference, measurement and error carry
  the regulated components, the k task axes (x, y, z order), then, for a 6-D
  task, 3 rotation vectors (axis * angle, base frame): of R_d, of R_e, and of
  R_d R_e^T (the orientation error).

Force sign convention: a Measurement's ``force`` and the laws' ``f_desired``
are the force the environment exerts ON the end-effector (what
/ft_sensor/wrench carries). The textbook's f_e (Siciliano ch. 9) is the force
of the end-effector on the environment, its negative; the force laws convert.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np

from rrp3_description import UnreachableError, damped_least_squares
from rrp3_description.kinematics import quaternion as kin_quaternion

from rrp3_ros import validation as v
from ..trajectory import Constant
from .base import TASK, ControlLaw, floats

#: Manipulability w = |det J_P| below which the inverse is damped (Nakamura &
#: Hanafusa's variable damping, Siciliano sec. 3.7.3): lambda^2 = LAMBDA_MAX^2
#: (1 - w / W_DLS)^2. At the nominal pose w = 0.094; w < W_DLS only within
#: ~0.3 rad of the fold of link 3 (q3 = +-pi/2, the top and bottom of the
#: workspace, z > 0.37 m or z < -0.07 m) or with the prismatic joint fully
#: retracted and link 3 near vertical. Units: J_P has columns in m/rad and
#: m/m, so w is in m^2; LAMBDA_MAX in m.
W_DLS = 0.03
LAMBDA_MAX = 0.1


AXES = 'xyz'


def parse_task_axes(value) -> tuple:
    """The indices of task_axes (distinct letters of "xyz"), in x, y, z order;
    ParameterValueError naming the parameter."""
    text = str(value).strip().lower()
    if not text or any(c not in AXES for c in text) or len(set(text)) != len(text):
        raise v.ParameterValueError(f'task_axes must be distinct letters of "xyz" (e.g. xyz, '
                                    f'xz), got {v.plain(value)!r}')
    return tuple(i for i, c in enumerate(AXES) if c in text)


def axis_values(name: str, value, axes: tuple = (0, 1, 2), positive: bool = False,
                fill: float = 0.0) -> np.ndarray:
    """A per-axis gain as 3 values (base axes x, y, z): one value for every axis,
    len(axes) values (the task axes in x, y, z order) or 3; the axes outside
    the task get ``fill`` when not given. Finite, >= 0 (or > 0 with positive)."""
    k = len(axes)
    try:
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise v.ParameterValueError(f'{name} must be numbers, got {v.plain(value)!r}') from None
    letters = ''.join(AXES[i] for i in axes)
    if a.size == 3:
        full = a.copy()
    elif a.size in (1, k):
        full = np.full(3, float(fill))
        full[list(axes)] = a
    else:
        sizes = '1 or 3' if k == 3 else f'1, {k} (one per task axis {letters}) or 3'
        raise v.ParameterValueError(f'{name} must have {sizes} values, got {a.size}: {a.tolist()}')
    used = full[list(axes)]
    if not np.all(np.isfinite(full)):
        raise v.ParameterValueError(f'{name} must be finite, got {a.tolist()}')
    if positive and np.any(used <= 0.0):
        raise v.ParameterValueError(f'{name} must be > 0, got {a.tolist()}')
    if np.any(used < 0.0):
        raise v.ParameterValueError(f'{name} must be >= 0, got {a.tolist()}')
    return full


def joint_values(name: str, value, n: int) -> np.ndarray:
    """A per-joint gain: n values or one for every joint, finite, >= 0."""
    try:
        a = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise v.ParameterValueError(f'{name} must be numbers, got {v.plain(value)!r}') from None
    if a.size == 1:
        a = np.full(n, float(a[0]))
    return v.gains(name, a, n)


def quaternion(R) -> np.ndarray:
    """The unit quaternion (eta, eps_x, eps_y, eps_z), eta >= 0, of a rotation
    matrix (Siciliano eq. 2.30): the model library's Shepperd form
    (rrp3_description.kinematics.quaternion, what /ee_pose carries), sign fixed."""
    R = np.asarray(R, dtype=float)
    x, y, z, w = kin_quaternion((*R[0], 0.0, *R[1], 0.0, *R[2], 0.0))
    out = np.array([w, x, y, z])
    return -out if out[0] < 0.0 else out


def orientation_error(R_d, R_e) -> np.ndarray:
    """e_O = eta_e eps_d - eta_d eps_e - S(eps_d) eps_e (Siciliano eq. 3.91), base frame:
    the vector part of Q_d * Q_e^-1, that is of the quaternion of R_d R_e^T, taken
    with eta >= 0 so that the error is sin(theta / 2) times the axis of the
    shorter rotation from R_e to R_d (|theta| <= pi; the two quaternions of
    R_e and R_d are thus consistently signed, even where eta_d = 0). Zero iff
    R_e = R_d."""
    R_d, R_e = np.asarray(R_d, dtype=float), np.asarray(R_e, dtype=float)
    return quaternion(R_d @ R_e.T)[1:]


def rotation_vector(R) -> np.ndarray:
    """axis * angle [rad] of a rotation matrix (angle in [0, pi])."""
    qv = quaternion(R)
    s = float(np.linalg.norm(qv[1:]))
    if s < 1e-15:
        return np.zeros(3)
    return (2.0 * math.atan2(s, qv[0]) / s) * qv[1:]


def damping(J: np.ndarray) -> float:
    """lambda^2 of the damped inverse of J (k x n): LAMBDA_MAX^2 (1 - w / W_DLS)^2
    for w = sqrt(det(J J^T)) < W_DLS, else 0 (the report's rule for any k, n)."""
    w = math.sqrt(max(float(np.linalg.det(J @ J.T)), 0.0))
    if w >= W_DLS:
        return 0.0
    lam = LAMBDA_MAX * (1.0 - w / W_DLS)
    return lam * lam


def damped_pinv(J: np.ndarray) -> np.ndarray:
    """J^+ = J^T (J J^T + lambda^2 I)^-1 (n x k), lambda^2 = damping(J): the
    model library's damped least squares with the identity as right-hand side."""
    return damped_least_squares(J, np.eye(J.shape[0]), math.sqrt(damping(J)))


def dynamically_consistent_inverse(J: np.ndarray, B: np.ndarray) -> np.ndarray:
    """J# = B^-1 J^T (J B^-1 J^T + lambda^2 I)^-1 (n x k), lambda^2 = damping(J);
    with lambda = 0, J J# = I and J (I - J# J) = 0."""
    BiJt = np.linalg.solve(B, J.T)
    return np.linalg.solve(J @ BiJt + damping(J) * np.eye(J.shape[0]), BiJt.T).T


def task_kinematics(robot, q: np.ndarray, qd: np.ndarray):
    """(p, J_P, Jdot_P qd): end-effector position [m], the 3 x n position Jacobian
    [m/rad | 1] and the bias acceleration Jdot_P(q, qd) qd [m/s^2], base frame.

    Same numbers as robot.ee_position, robot.jacobian(q)[:3] and
    robot.jacobian_dot(q, qd)[:3] @ qd (checked by the tests), in one pass:
    the robot's ``task_kinematics`` kernel.
    """
    n = robot.n
    k = robot.kernel('task_kinematics')(q.tolist(), qd.tolist())
    return np.array(k[:3]), np.array(k[3:3 + 3 * n]).reshape(3, n), np.array(k[3 + 3 * n:])


def position_jacobian(robot, q: np.ndarray):
    """(p, J_P): end-effector position [m] and the 3 x n position Jacobian."""
    n = robot.n
    k = robot.kernel('task_kinematics')(q.tolist(), [0.0] * n)
    return np.array(k[:3]), np.array(k[3:3 + 3 * n]).reshape(3, n)


def robust_solve(J: np.ndarray, v: np.ndarray) -> np.ndarray:
    """J^-1 v, damped near singularities (Siciliano sec. 3.7.3, eq. 3.59 damped).

    Away from singularities (w = |det J| >= W_DLS) the exact inverse; closer,
    the damped least-squares solution J^T (J J^T + lambda^2 I)^-1 v with
    lambda^2 = LAMBDA_MAX^2 (1 - w / W_DLS)^2, continuous at w = W_DLS and
    bounded at w = 0 (gain <= 1 / (2 LAMBDA_MAX) along a lost direction).
    """
    return np.array(solve_components(np.asarray(J, dtype=float).reshape(-1).tolist(),
                                     np.asarray(v, dtype=float).tolist()))


def solve_components(J: list, v: list) -> list:
    """:func:`robust_solve` on floats: J as 9 numbers row-major, v as 3; a list."""
    a, b, c, d, e, f, g, h, i = J
    c0, c1, c2 = e * i - f * h, f * g - d * i, d * h - e * g     # cofactors of row 0
    det = a * c0 + b * c1 + c * c2
    w = abs(det)
    if w >= W_DLS:
        x, y, z = v
        inv = 1.0 / det
        return [(c0 * x + (c * h - b * i) * y + (b * f - c * e) * z) * inv,
                (c1 * x + (a * i - c * g) * y + (c * d - a * f) * z) * inv,
                (c2 * x + (b * g - a * h) * y + (a * e - b * d) * z) * inv]
    # Damped: y = (J J^T + lambda^2 I)^-1 v by Cholesky (the matrix is symmetric
    # positive definite: lambda > 0 here), then J^T y; on floats, as the rest.
    lam = LAMBDA_MAX * (1.0 - w / W_DLS)
    l2 = lam * lam
    a00, a01, a02 = a * a + b * b + c * c + l2, a * d + b * e + c * f, a * g + b * h + c * i
    a11, a12 = d * d + e * e + f * f + l2, d * g + e * h + f * i
    a22 = g * g + h * h + i * i + l2
    l00 = math.sqrt(a00)
    l10, l20 = a01 / l00, a02 / l00
    l11 = math.sqrt(a11 - l10 * l10)
    l21 = (a12 - l20 * l10) / l11
    l22 = math.sqrt(a22 - l20 * l20 - l21 * l21)
    y0 = v[0] / l00                                  # L y' = v, then L^T y = y'
    y1 = (v[1] - l10 * y0) / l11
    y2 = (v[2] - l20 * y0 - l21 * y1) / l22
    y2 = y2 / l22
    y1 = (y1 - l21 * y2) / l11
    y0 = (y0 - l10 * y1 - l20 * y2) / l00
    return [a * y0 + d * y1 + g * y2, b * y0 + e * y1 + h * y2, c * y0 + f * y1 + i * y2]


# 3-vectors and 3x3 matrices (9 numbers, row-major) on floats: the task-space
# laws run on these (a numpy call on a (3,) array costs ~20 float operations).
def mat_vec(M, v) -> list:
    """M v (M 3 x len(v), row-major)."""
    n = len(v)
    if n != 3:
        return [sum(M[r * n + j] * v[j] for j in range(n)) for r in range(3)]
    return [M[0] * v[0] + M[1] * v[1] + M[2] * v[2], M[3] * v[0] + M[4] * v[1] + M[5] * v[2],
            M[6] * v[0] + M[7] * v[1] + M[8] * v[2]]


def mat_t_vec(M, v) -> list:
    """M^T v (M 3 x n, row-major)."""
    n = len(M) // 3
    if n != 3:
        return [M[j] * v[0] + M[n + j] * v[1] + M[2 * n + j] * v[2] for j in range(n)]
    return [M[0] * v[0] + M[3] * v[1] + M[6] * v[2], M[1] * v[0] + M[4] * v[1] + M[7] * v[2],
            M[2] * v[0] + M[5] * v[1] + M[8] * v[2]]


def mat_mat(A, B) -> list:
    """A B, A 3x3, B 3 x n (the products summed in k order)."""
    n = len(B) // 3
    if n != 3:
        return [A[3 * r] * B[j] + A[3 * r + 1] * B[n + j] + A[3 * r + 2] * B[2 * n + j]
                for r in range(3) for j in range(n)]
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = A
    b0, b1, b2, b3, b4, b5, b6, b7, b8 = B
    return [a0 * b0 + a1 * b3 + a2 * b6, a0 * b1 + a1 * b4 + a2 * b7, a0 * b2 + a1 * b5 + a2 * b8,
            a3 * b0 + a4 * b3 + a5 * b6, a3 * b1 + a4 * b4 + a5 * b7, a3 * b2 + a4 * b5 + a5 * b8,
            a6 * b0 + a7 * b3 + a8 * b6, a6 * b1 + a7 * b4 + a8 * b7, a6 * b2 + a7 * b5 + a8 * b8]


def unreachable_reason(robot, x) -> Optional[str]:
    """None if the position x [m, base frame] is reachable inside the joint
    limits, else the reason (robot.ik's UnreachableError message)."""
    try:
        robot.ik(np.asarray(x, dtype=float))
    except UnreachableError as e:
        return str(e)
    return None


class TaskSpaceLaw(ControlLaw):
    """A law whose reference is the end-effector position x_d [m, base frame].

    ``x_desired`` (a constructor argument of every task-space law) is the
    constant set-point it starts with when no ``reference`` is given; the
    node replaces it with a quintic when trajectory_duration > 0.

    ``task_axes``, ``q_rest``, ``posture_kp``, ``posture_kd`` (and, for the
    laws that take one, ``orientation``, the desired rotation R_d) choose the
    task on an arm other than the report's (module doc). The report's arm
    (n = 3, task_axes xyz, no orientation) takes the float path: ``_square``.
    """

    space = TASK
    #: The parameters of the task's shape, which every task-space law reads.
    task_parameters = ('task_axes', 'q_rest', 'posture_kp', 'posture_kd')

    def __init__(self, robot, reference=None, x_desired=None, task_axes='xyz', q_rest=(),
                 posture_kp=0.0, posture_kd=0.0, orientation=None) -> None:
        if reference is None and x_desired is not None:
            reference = Constant(v.vector('x_desired', x_desired, 3))
        super().__init__(robot, reference)
        n = robot.n
        self.axes = parse_task_axes(task_axes)
        self.R_task = None if orientation is None else np.asarray(orientation, dtype=float)
        if self.R_task is not None and n < 6:
            raise v.ParameterValueError(
                f'{self.name}: orientation_desired is given, but orientation needs 6 joints; '
                f'this arm has {n}: leave orientation_desired empty ([]) for a position task')
        k = len(self.axes) + (3 if self.R_task is not None else 0)
        if k > n:
            letters = ''.join(AXES[i] for i in self.axes)
            what = ('a 3-D position task' if len(self.axes) == 3 and self.R_task is None
                    else f'a {k}-D task (task_axes {letters}'
                         + (' and orientation)' if self.R_task is not None else ')'))
            raise v.ParameterValueError(
                f'{self.name}: {what} needs at least {k} joints; this arm has {n}: choose at '
                f'most {n} task_axes, e.g. {"xz" if n == 2 else "z"}')
        self.k = k                       #: the task's dimension
        self._square = n == 3 and k == 3 and self.R_task is None
        rest = np.asarray(q_rest, dtype=float).reshape(-1) if np.size(q_rest) else robot.home
        self.q_rest = v.vector('q_rest', rest, n)
        self.posture_kp = joint_values('posture_kp', posture_kp, n)
        self.posture_kd = joint_values('posture_kd', posture_kd, n)
        # The one-state kernels the laws call on floats (robot.kernel).
        self._kinematics = robot.kernel('task_kinematics')     # p (3), J_P (3n), Jdot_P qd (3)
        self._gravity = robot.kernel('gravity')
        self._dynamics = robot.kernel('newton_euler')

    def _gains(self, name: str, value, positive: bool = False, fill: float = 0.0) -> np.ndarray:
        """A per-axis gain of this law's task as 3 values (base axes; see axis_values)."""
        return axis_values(name, value, self.axes, positive, fill)

    def _task_state(self, m) -> tuple:
        """(q, qd, p, J_P, Jdot_P qd) of a measurement as lists of floats
        (J_P: 3 x n, row-major)."""
        q, qd = floats(m.q), floats(m.qd)
        k = self._kinematics(q, qd)
        n3 = 3 + 3 * len(q)
        return q, qd, k[0:3], k[3:n3], k[n3:n3 + 3]

    # -- the general task (numpy): any n, task_axes, orientation -----------------
    def _rows(self, J: list, n: int) -> np.ndarray:
        """The task-axis rows of a 3 x n matrix given row-major."""
        return np.asarray(J, dtype=float).reshape(3, n)[list(self.axes)]

    def _orientation_rows(self, q: list, qd: list):
        """(J_O (3 x n), omega = J_O q', Jdot_O q', e_O, R_e) at q, q'."""
        a = np.asarray(q, dtype=float)
        b = np.asarray(qd, dtype=float)
        J_O = self.robot.jacobian(a)[3:]
        R_e = self.robot.fk(a)[:3, :3]
        return J_O, J_O @ b, self.robot.jacobian_dot(a, b)[3:] @ b, \
            orientation_error(self.R_task, R_e), R_e

    def _posture(self, q: list, qd: list) -> np.ndarray:
        """y0 = K_Pn (q_rest - q) - K_Dn q' (torque or acceleration, by the law)."""
        return self.posture_kp * (self.q_rest - np.asarray(q)) - self.posture_kd * np.asarray(qd)

    def _general_pd(self, q: list, qd: list, J: np.ndarray, F: np.ndarray) -> list:
        """g + J^T F + (I - J^T J^+T) y0 (J: k x n task rows, F: k task forces), clipped."""
        u = np.asarray(self._gravity(q)) + J.T @ F
        if self.robot.n > J.shape[0]:
            y0 = self._posture(q, qd)
            u = u + y0 - J.T @ (damped_pinv(J).T @ y0)
        return clip_effort(self.robot, u.tolist())

    def _general_solve(self, q: list, qd: list, J: np.ndarray, b: np.ndarray) -> list:
        """y with J y = b (b = a_task - J' q'): the damped J^+ b when n = k, else
        J# b + (I - J# J) y0 with the dynamically consistent J# (module doc)."""
        if self.robot.n == J.shape[0]:
            return (damped_pinv(J) @ b).tolist()
        Jh = dynamically_consistent_inverse(J, self.robot.mass_matrix(np.asarray(q)))
        y0 = self._posture(q, qd)
        return (Jh @ b + y0 - Jh @ (J @ y0)).tolist()

    def _pd_gravity(self, q, qd, A, err, kp, kd, rot=None) -> list:
        """g(q) + A^T (K_P err - K_D A qd), clipped (eq. 8.110, A = J_P, err = x~;
        or its desired-frame form, A = J_Ad, err = x~ in the desired frame).

        Off the report's arm: the rows of task_axes, the posture term of a
        redundant arm and, with ``rot`` = (J_O, F_O), orientation rows of force F_O."""
        v = mat_vec(A, qd)
        f = [kp[i] * err[i] - kd[i] * v[i] for i in range(3)]
        if self._square:
            w = mat_t_vec(A, f)
            g = self._gravity(q)
            return clip_effort(self.robot, [g[i] + w[i] for i in range(3)])
        n = len(q)
        J, F = self._rows(A, n), np.asarray(f)[list(self.axes)]
        if rot is not None:
            J, F = np.vstack([J, rot[0]]), np.concatenate([F, rot[1]])
        return self._general_pd(q, qd, J, F)

    def _solve(self, q, qd, J, b, rot=None) -> list:
        """J^-1 b (3 numbers, base axes) on the report's arm (solve_components);
        elsewhere the task-axis rows (and ``rot`` = (J_O, b_O) orientation rows)
        through _general_solve."""
        if self._square:
            return solve_components(J, b)
        rows, bk = self._rows(J, len(q)), np.asarray(b, dtype=float)[list(self.axes)]
        if rot is not None:
            rows, bk = np.vstack([rows, rot[0]]), np.concatenate([bk, rot[1]])
        return self._general_solve(q, qd, rows, bk)

    def _inner_motion(self, q, qd, J, bias, xdd, f) -> list:
        """inner_motion_loop on this law's task: u = B y + n + J_P^T f_e with
        J y = xdd - J' q' on the task rows (Siciliano eqs. 9.50-9.51, clipped)."""
        if self._square:
            return inner_motion_loop(self.robot, self._dynamics, q, qd, J, bias, xdd, f)
        y = self._solve(q, qd, J, [xdd[i] - bias[i] for i in range(3)])
        tau, jf = self._dynamics(q, qd, y), mat_t_vec(J, f)
        return clip_effort(self.robot, [tau[i] - jf[i] for i in range(len(q))])

    def _published(self, x_d, x, e, rot=None) -> tuple:
        """(reference, measurement, error) for ~/state: as given on the report's
        arm; else the task-axis components, then, with ``rot`` = R_e, the
        rotation vectors of R_d, R_e and R_d R_e^T (module doc)."""
        if self._square:
            return x_d, x, e
        ax = self.axes
        out = ([x_d[i] for i in ax], [x[i] for i in ax], [e[i] for i in ax])
        if rot is not None:
            R_d = self.R_task
            out[0].extend(rotation_vector(R_d).tolist())
            out[1].extend(rotation_vector(rot).tolist())
            out[2].extend(rotation_vector(R_d @ rot.T).tolist())
        return out

    def coordinates(self, q: np.ndarray) -> np.ndarray:
        """The end-effector position x_e(q) [m, base frame]: what the law regulates
        (all 3 components: x_desired and its trajectory are 3-D points)."""
        return self.robot.ee_position(q)

    def check_target(self, x) -> Optional[str]:
        """A warning naming the target and why it cannot be reached, or None.

        An unreachable target is still accepted: the law stays bounded (efforts
        saturate, the damped inverse keeps y finite at the workspace boundary)
        and the error settles at a non-zero value (report sec. 5.4). With
        task_axes of fewer than 3 letters the point checked has the other
        components of the end-effector at Robot.home (a planar arm's plane).
        """
        x = np.asarray(x, dtype=float)
        point = x
        if len(self.axes) < 3:
            point = self.robot.ee_position(self.robot.home).copy()
            point[list(self.axes)] = x[list(self.axes)]
        why = unreachable_reason(self.robot, point)
        if why is None:
            return None
        return (f'{self.name}: target x_desired = {x.tolist()} m is '
                f'outside the workspace ({why}); the arm will stop at the boundary with a '
                'steady error')


def inner_motion_loop(robot, dynamics, q: list, qd: list, J: list, bias: list, xdd: list,
                      f: list) -> list:
    """u = B y + n + J^T f_e, y = J^-1 (xdd - J' q') (Siciliano eqs. 9.50-9.51, clipped):
    with an exact model the end-effector's acceleration is xdd [m/s^2, base
    frame] whatever the measured contact force f (sensor convention, f_e = -f).

    On floats (see task.py), the report's (square) arm: q, qd, the bias J' q'
    (TaskSpaceLaw._task_state), xdd and f 3 numbers each, J 9 (row-major);
    ``dynamics`` is the robot's 'newton_euler' kernel. Any other task:
    TaskSpaceLaw._inner_motion.
    """
    y = solve_components(J, [xdd[i] - bias[i] for i in range(3)])
    # B y + n - J_P^T f = B y + n + J^T f_e: the same as
    # robot.inverse_dynamics(q, q', y, f_ext=f), without a second pass over the chain.
    tau, jf = dynamics(q, qd, y), mat_t_vec(J, f)
    return clip_effort(robot, [tau[i] - jf[i] for i in range(3)])


def clip_effort(robot, u) -> list:
    """u clipped to the robot's effort limits [N m | N] (what the plant applies), a list.

    With finite q, q', forces and gains every law's u is finite (the damped
    inverse has no division by zero); the node refuses to send a non-finite
    effort in any case.
    """
    return [m if x > m else (-m if x < -m else x) for x, m in zip(u, robot.effort_limit.tolist())]


def diagonal_gains(name: str, value, positive: bool = False) -> np.ndarray:
    """A per-axis gain (3 values, base frame, or one for all): finite, >= 0 (or > 0)."""
    return axis_values(name, value, (0, 1, 2), positive)
