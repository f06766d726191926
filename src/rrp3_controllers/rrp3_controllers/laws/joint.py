"""Joint-space laws: the report's sections 5.1 and 5.2."""
from __future__ import annotations

import numpy as np

from rrp3_ros import validation as v
from ..trajectory import Constant, components
from .base import JOINT, ControlLaw, LawOutput, Measurement, floats


class _JointGainsLaw(ControlLaw):
    """A joint-space law with per-joint gains kp, kd and a q_desired set-point
    (the reference it starts with when none is given), on any serial arm.

    kp, kd: one value per joint of the robot, or one value for every joint
    (ParameterValueError naming the gain, the robot and its joints otherwise);
    q_desired: one value per joint.
    """

    space = JOINT
    parameters = ('kp', 'kd', 'q_desired')
    _kernel: str       #: the robot kernel the law evaluates (robot.kernel)

    def __init__(self, robot, kp, kd, q_desired=None, reference=None) -> None:
        if reference is None:
            reference = Constant(np.zeros(robot.n) if q_desired is None
                                 else v.per_joint('q_desired', q_desired, robot))
        super().__init__(robot, reference)
        self.kp = v.per_joint('kp', kp, robot, minimum=0.0, one=True, report_default=True)
        self.kd = v.per_joint('kd', kd, robot, minimum=0.0, one=True, report_default=True)
        # Both laws are a few float operations per joint: they run on Python
        # floats and the robot's one-state kernels (a numpy call on a (3,)
        # array costs as much as ~20 float operations).
        self._kp, self._kd = self.kp.tolist(), self.kd.tolist()
        self._model = robot.kernel(self._kernel)


class JointPDGravity(_JointGainsLaw):
    """PD control with gravity compensation in joint space (report 5.1).

    u = g(q) + K_P q~ - K_D q',  q~ = q_d - q   (Siciliano et al. eq. 8.51)

    K_P, K_D: diagonal, per joint [N m/rad | N/m], [N m s/rad | N s/m]. With
    K_P, K_D > 0 the set-point is globally asymptotically stable (Lyapunov,
    sec. 8.5.2).
    """

    name = 'joint_pd_gravity'
    _kernel = 'gravity'

    def compute(self, m: Measurement) -> LawOutput:
        q_d = components(self.reference, m.t)[0]
        q, qd, kp, kd = floats(m.q), floats(m.qd), self._kp, self._kd
        e = [a - b for a, b in zip(q_d, q)]
        g = self._model(q)
        u = [g[i] + kp[i] * e[i] - kd[i] * qd[i] for i in range(len(q))]
        return LawOutput(u, q_d, q, e)


class JointInverseDynamics(_JointGainsLaw):
    """Inverse dynamics control in joint space (report 5.2).

    u = B(q) y + C(q, q') q' + F(q') + g(q),
    y = q''_d + K_D (q'_d - q') + K_P (q_d - q)   (Siciliano et al. 8.57, 8.58)

    The nonlinear terms come from one Newton-Euler call with q'' = y. With an
    exact model the error obeys q~'' + K_D q~' + K_P q~ = 0: K_P = w^2,
    K_D = 2 zeta w per joint [1/s^2], [1/s].
    """

    name = 'joint_inverse_dynamics'
    _kernel = 'newton_euler'

    def compute(self, m: Measurement) -> LawOutput:
        q_d, qd_d, qdd_d = components(self.reference, m.t)
        q, qd, kp, kd = floats(m.q), floats(m.qd), self._kp, self._kd
        e = [a - b for a, b in zip(q_d, q)]
        y = [qdd_d[i] + kd[i] * (qd_d[i] - qd[i]) + kp[i] * e[i] for i in range(len(q))]
        u = self._model(q, qd, y)
        return LawOutput(u, q_d, q, e)
