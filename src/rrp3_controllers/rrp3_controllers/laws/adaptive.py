"""Adaptive control in joint space (Siciliano et al. sec. 8.5.4, Slotine-Li)."""
from __future__ import annotations

from typing import Optional

import numpy as np

from rrp3_description import inertial_parameters
from rrp3_description.regressor import PARAMETERS_PER_LINK

from rrp3_ros import validation as v
from ..trajectory import Constant, components
from .base import JOINT, ControlLaw, LawOutput, Measurement, floats
from .force import MAX_DT
from .task import clip_effort, joint_values


class Adaptive(ControlLaw):
    """Slotine-Li adaptive control in joint space (Siciliano et al. sec. 8.5.4).

    q'_r = q'_d + Lambda q~,  q''_r = q''_d + Lambda q~',  sigma = q'_r - q' = q~' + Lambda q~,
    u = Y(q, q', q'_r, q''_r) pi^ + K_D sigma + F(q')       (the control law)
    pi^' = K_pi^-1 Y^T sigma                                (the adaptation law)

    Y is the regressor of rrp3_description (Y pi = B q''_r + C q'_r + g, the
    dynamics linear in the ten inertial parameters of each link: mass, first
    moments m c, inertia about the link frame's origin); pi^(0) is the
    parameters of the model the controller believes (robot_description_file,
    payload_mass), F(q') that model's friction (not adapted). Any number of
    joints; a model with motor terms is refused (unsupported). With
    V = 1/2 sigma^T B sigma + 1/2 q~^T Lambda K_D q~ + 1/2 pi~^T K_pi pi~,
    V' = -q~'^T K_D q~' - q~^T Lambda K_D Lambda q~ <= 0: the tracking error
    goes to zero whatever the model error; pi^ need not converge to pi.

    kd = K_D per joint [N m s/rad | N s/m], lambda = Lambda per joint [1/s]
    (n values, or one for every joint),
    adaptation_gain = K_pi^-1, one value per kind of inertial parameter
    (m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz), the same
    for every link. pi^ is integrated over the stamp differences (explicit
    Euler, at most MAX_DT per step) and published on ~/state.
    """

    name = 'adaptive'
    space = JOINT
    parameters = ('kd', 'lambda', 'adaptation_gain', 'q_desired')

    @classmethod
    def unsupported(cls, robot) -> Optional[str]:
        """Any serial arm whose model the regressor covers: links only (the
        regressor has no motor terms, gear ratios or rotor inertias)."""
        try:
            inertial_parameters(robot)
        except ValueError as e:
            return f'the Slotine-Li regressor needs a model without motors: {e}'
        return None

    def __init__(self, robot, kd, adaptation_gain, q_desired=None, reference=None,
                 **gains) -> None:
        if set(gains) != {'lambda'}:
            raise TypeError(f'{self.name}: expected the keyword lambda, got {sorted(gains)}')
        if reference is None and q_desired is not None:
            reference = Constant(v.vector('q_desired', q_desired, robot.n))
        super().__init__(robot, reference)
        self.kd = joint_values('kd', kd, robot.n)
        self.lam = joint_values('lambda', gains['lambda'], robot.n)
        gamma = v.gains('adaptation_gain', adaptation_gain, PARAMETERS_PER_LINK)
        self.gamma = np.tile(gamma, robot.n)
        try:
            self.pi0 = inertial_parameters(robot)
        except ValueError as e:
            raise v.ParameterValueError(f'{self.name}: {e}') from None
        self._lam, self._kd = self.lam.tolist(), self.kd.tolist()
        self._viscous, self._coulomb = list(robot.model.viscous), list(robot.model.coulomb)
        self._regressor = robot.kernel('regressor')
        self.reset()

    def reset(self) -> None:
        self.estimate = self.pi0.copy()           #: pi^
        self.t: Optional[float] = None

    def take_state(self, old) -> None:
        if type(old) is type(self):
            self.estimate, self.t = old.estimate, old.t

    def compute(self, m: Measurement) -> LawOutput:
        # Floats and the robot's 'regressor' kernel (C for the packaged robot);
        # numpy only for the products with the n x 10 n regressor.
        q_d, qd_d, qdd_d = components(self.reference, m.t)
        q, qd, lam, n = floats(m.q), floats(m.qd), self._lam, self.robot.n
        e = [a - b for a, b in zip(q_d, q)]
        ed = [a - b for a, b in zip(qd_d, qd)]
        qd_r = [qd_d[i] + lam[i] * e[i] for i in range(n)]
        sigma = [ed[i] + lam[i] * e[i] for i in range(n)]
        y = self._regressor(q, qd, qd_r, [qdd_d[i] + lam[i] * ed[i] for i in range(n)])
        Y = np.fromiter(y, dtype=float, count=len(y))     # (np.array of a tuple: ~2x the time)
        Y.shape = (n, Y.size // n)
        if self.t is not None and m.t > self.t:
            self.estimate = self.estimate + min(m.t - self.t, MAX_DT) * self.gamma * (
                np.array(sigma) @ Y)
        self.t = m.t
        u = (Y @ self.estimate).tolist()
        kd, fv, fs = self._kd, self._viscous, self._coulomb
        effort = [u[i] + kd[i] * sigma[i] + (fv[i] * qd[i] + fs[i] * _sign(qd[i])) for i in range(n)]
        return LawOutput(clip_effort(self.robot, effort), q_d, q, e,
                         parameter_estimate=self.estimate.copy())


def _sign(x: float) -> float:
    return float((x > 0.0) - (x < 0.0))
