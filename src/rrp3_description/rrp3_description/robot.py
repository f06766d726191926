"""The :class:`Robot` facade: one object with the whole model of the arm."""
from __future__ import annotations

import functools
from pathlib import Path
from typing import Any, Callable, Literal

import numpy as np

from . import kinematics as kin
from .batch import backend_for, pack, split
from .chain import frames_flat, jacobian_columns
from .dynamics import bdot, christoffel_matrix, kinetic_gradient, mass_terms
from .ik import PositionIK
from .linalg import solve_spd
from .model import Model
from .newton_euler import rnea
from .params import RobotParams, load_params
from .paths import packaged_robot_yaml

__all__ = ["Robot", "load_robot"]

Method = Literal["newton_euler", "lagrange", "lagrange_derivatives"]


def _readonly(values: list[float]) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.setflags(write=False)
    return a


#: Vectorised calls run in blocks of this many states, so that the (N,)
#: temporaries of the kernels stay in cache (about 1.8x faster at N = 1e5).
CHUNK = 8192


def _in_chunks(method: Callable) -> Callable:
    """Run a vectorised method block by block over states when N > CHUNK.

    Positional/keyword numpy arguments of shape (N, k) are sliced; everything
    else is passed on unchanged; the results are concatenated along axis 0.
    """
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        a0 = args[0] if args else None
        if not (isinstance(a0, np.ndarray) and a0.ndim == 2 and a0.shape[0] > CHUNK):
            return method(self, *args, **kwargs)
        N = a0.shape[0]

        def cut(v, sl):
            return v[sl] if isinstance(v, np.ndarray) and v.ndim == 2 and v.shape[0] == N else v
        parts = []
        for start in range(0, N, CHUNK):
            sl = slice(start, start + CHUNK)
            parts.append(method(self, *(cut(a, sl) for a in args), **{k: cut(v, sl) for k, v in kwargs.items()}))
        return np.concatenate(parts)
    return wrapper


def load_robot(path: str | Path | None = None) -> "Robot":
    """Load a robot.yaml (default: the packaged one, see :mod:`.paths`)."""
    return Robot(load_params(packaged_robot_yaml() if path is None else path))


class Robot:
    """Kinematics and dynamics of the arm described by ``params``.

    Units: q in rad (revolute) / m (prismatic); qd, qdd per s, per s^2;
    tau in N m / N; positions in m; everything spatial in base_link.
    Functions documented as vectorised accept arrays of shape (N, n) and
    return a leading N axis.
    """

    def __init__(self, params: RobotParams) -> None:
        self.params = params
        self.model = Model.from_params(params)
        self.n = self.model.n
        self.joint_names = tuple(j.name for j in params.joints)
        self.lower = _readonly([j.limits.lower for j in params.joints])
        self.upper = _readonly([j.limits.upper for j in params.joints])
        self.effort_limit = _readonly([j.limits.effort for j in params.joints])
        self.velocity_limit = _readonly([j.limits.velocity for j in params.joints])
        self._ik = PositionIK(params)

    def with_friction(self, viscous: Any = None, coulomb: Any = None) -> "Robot":
        """A copy of this robot with other joint friction (per joint; None keeps it).

        viscous: N m s/rad | N s/m, coulomb: N m | N; each >= 0 and finite.
        """
        import dataclasses
        from .errors import RobotDescriptionError
        joints = []
        for i, j in enumerate(self.params.joints):
            f = j.friction
            for name, values in (("viscous", viscous), ("coulomb", coulomb)):
                if values is None:
                    continue
                v = np.asarray(values, dtype=float).reshape(-1)
                if v.shape != (self.n,) or not np.all(np.isfinite(v)) or np.any(v < 0.0):
                    raise RobotDescriptionError(
                        f"friction {name} must be {self.n} finite values >= 0, got {v.tolist()}")
                f = dataclasses.replace(f, **{name: float(v[i])})
            joints.append(dataclasses.replace(j, friction=f))
        return Robot(dataclasses.replace(self.params, joints=tuple(joints)))

    def __repr__(self) -> str:
        return f"Robot({self.params.name!r}, joints={self.joint_names}, source={self.params.source!r})"

    # ---------------------------------------------------------------- kinematics
    @_in_chunks
    def fk(self, q: Any) -> np.ndarray:
        """4x4 pose base_link -> end-effector (report eq. 3); vectorised."""
        return kin.fk(self.model, q)

    def frames(self, q: Any) -> list[np.ndarray]:
        """Poses of base, frame 0..n and end-effector, all in base_link; vectorised."""
        return kin.frames(self.model, q)

    @_in_chunks
    def ee_position(self, q: Any) -> np.ndarray:
        """End-effector position (m, base_link); vectorised."""
        return kin.ee_position(self.model, q)

    def ik(self, p: Any) -> list[np.ndarray]:
        """All joint vectors inside the limits reaching position p (m, base_link),
        sorted; raises UnreachableError saying why if there is none (report eqs. 5-11)."""
        return self._ik.solve(p)

    @_in_chunks
    def jacobian(self, q: Any) -> np.ndarray:
        """6 x n geometric Jacobian [linear; angular], base frame, end-effector
        point (Siciliano eq. 3.30); vectorised."""
        return kin.jacobian(self.model, q)

    def analytical_jacobian(self, q: Any) -> np.ndarray:
        """6 x n analytical Jacobian of [p; ZYZ(R_be)] = [J_P; T(phi)^-1 J_O] (eq. 3.66)."""
        return kin.analytical_jacobian(self.model, q)

    def jacobian_dot(self, q: Any, qd: Any) -> np.ndarray:
        """d/dt of the geometric Jacobian along qd (6 x n, analytic)."""
        return kin.jacobian_dot(self.model, q, qd)

    def analytical_jacobian_dot(self, q: Any, qd: Any) -> np.ndarray:
        """d/dt of the analytical Jacobian along qd (6 x n)."""
        return kin.analytical_jacobian_dot(self.model, q, qd)

    @staticmethod
    def zyz(R: Any) -> np.ndarray:
        """ZYZ Euler angles (phi, theta, psi) of R, sin(theta) > 0 branch (eq. 2.19)."""
        return kin.zyz(R)

    # ------------------------------------------------------------------ dynamics
    @_in_chunks
    def mass_matrix(self, q: Any) -> np.ndarray:
        """B(q), n x n, symmetric positive definite (Siciliano eq. 7.32, with rotors); vectorised."""
        qs, batch = split(q, self.n)
        B = mass_terms(self.model, qs, backend_for(batch))[0]
        return pack([v for row in B for v in row], (self.n, self.n), batch)

    @_in_chunks
    def mass_matrix_derivative(self, q: Any) -> np.ndarray:
        """dB/dq as an array D[k, i, j] = d b_ij / d q_k (analytic); vectorised."""
        qs, batch = split(q, self.n)
        dB = mass_terms(self.model, qs, backend_for(batch), derivative=True)[1]
        n = self.n
        out = pack([v for Dk in dB for row in Dk for v in row], (n, n, n), batch)
        return out

    @_in_chunks
    def coriolis_matrix(self, q: Any, qd: Any) -> np.ndarray:
        """C(q, qd) from the Christoffel symbols (eq. 7.45): Bdot - 2C is skew; vectorised."""
        qs, batch = split(q, self.n)
        qds, _ = split(qd, self.n, "qd")
        dB = mass_terms(self.model, qs, backend_for(batch), derivative=True)[1]
        C = christoffel_matrix(dB, qds)
        return pack([v for row in C for v in row], (self.n, self.n), batch)

    @_in_chunks
    def gravity(self, q: Any) -> np.ndarray:
        """g(q) = -sum m g0^T J_P (eq. 7.39), N m / N; vectorised."""
        qs, batch = split(q, self.n)
        g = mass_terms(self.model, qs, backend_for(batch), gravity=True, inertia=False)[2]
        return pack(g, (self.n,), batch)

    def friction(self, qd: Any) -> np.ndarray:
        """Joint friction F_v qd + F_s sign(qd) (Siciliano sec. 7.3), N m / N; vectorised."""
        qd = np.asarray(qd, dtype=float)
        fv = np.array(self.model.viscous)
        fs = np.array(self.model.coulomb)
        return fv * qd + fs * np.sign(qd)

    @_in_chunks
    def kinetic_energy(self, q: Any, qd: Any) -> Any:
        """K = 1/2 qd^T B(q) qd (Siciliano sec. 7.1), J; vectorised."""
        qs, batch = split(q, self.n)
        qds, _ = split(qd, self.n, "qd")
        B = mass_terms(self.model, qs, backend_for(batch))[0]
        k = 0.0
        for i in range(self.n):
            for j in range(self.n):
                k = k + qds[i] * B[i][j] * qds[j]
        return 0.5 * k

    @_in_chunks
    def potential_energy(self, q: Any) -> Any:
        """U = -sum m g0^T p_C over links and rotors (Siciliano sec. 7.1.3), J, zero at the base-frame origin; vectorised."""
        qs, batch = split(q, self.n)
        U = mass_terms(self.model, qs, backend_for(batch), gravity=True, inertia=False)[3]
        return U if batch is None else np.broadcast_to(U, (batch,)).copy()

    @_in_chunks
    def total_energy(self, q: Any, qd: Any) -> Any:
        """K + U, J; vectorised."""
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    # ---------------------------------------------------------- external wrench
    def _wrench(self, f_ext: Any, batch: int | None) -> list:
        a = np.asarray(f_ext, dtype=float)
        if a.shape[-1:] not in ((3,), (6,)) or a.ndim > 2 or (a.ndim == 2 and batch is None) \
                or (a.ndim == 2 and a.shape[0] != batch):
            raise ValueError(f"f_ext must be 3 forces or a 6-wrench (force; moment), per state; got {a.shape}")
        cols = a.tolist() if a.ndim == 1 else list(np.ascontiguousarray(a.T))
        return cols + [0.0, 0.0, 0.0] if len(cols) == 3 else cols

    def _tip(self, qs: list, f_ext: Any, batch: int | None, be) -> list:
        """-f_ext expressed in frame n, moment about the origin of frame n (NE's f_{n+1}, mu_{n+1})."""
        Fx, Fy, Fz, Mx, My, Mz = self._wrench(f_ext, batch)
        T = frames_flat(self.model, qs, be)[self.model.n]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = T[:9]
        fx, fy, fz = -(r00 * Fx + r10 * Fy + r20 * Fz), -(r01 * Fx + r11 * Fy + r21 * Fz), -(r02 * Fx + r12 * Fy + r22 * Fz)
        mx, my, mz = -(r00 * Mx + r10 * My + r20 * Mz), -(r01 * Mx + r11 * My + r21 * Mz), -(r02 * Mx + r12 * My + r22 * Mz)
        tx, ty, tz = self.model.ee[9:12]                  # frame n -> ee origin, in frame n
        return [fx, fy, fz, mx + ty * fz - tz * fy, my + tz * fx - tx * fz, mz + tx * fy - ty * fx]

    def _jt_wrench(self, qs: list, f_ext: Any, batch: int | None, be) -> list:
        """J^T f_ext (N m / N): J the linear part for 3 forces, the full geometric J for a 6-wrench."""
        Fx, Fy, Fz, Mx, My, Mz = self._wrench(f_ext, batch)
        F = frames_flat(self.model, qs, be)
        P, A = jacobian_columns(self.model, F, F[-1][9:12])
        out = []
        for j in range(self.n):
            v = P[j][0] * Fx + P[j][1] * Fy + P[j][2] * Fz
            if A[j] is not None:
                v = v + A[j][0] * Mx + A[j][1] * My + A[j][2] * Mz
            out.append(v)
        return out

    # ------------------------------------------------------- inverse / forward
    @_in_chunks
    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any, method: Method = "newton_euler",
                         f_ext: Any = None) -> np.ndarray:
        """Joint forces tau = B qdd + C qd + g + friction(qd) - J^T f_ext (N m / N); vectorised.

        ``f_ext``: the wrench the environment exerts ON the end-effector, base
        frame: 3 forces (N) applied at the end-effector point, or 6 values
        (force N; moment N m about the end-effector point).
        ``method``:
          * "newton_euler": recursive NE with augmented links (Siciliano eqs.
            7.107-7.114); the end-effector's reaction -f_ext starts the
            backward recursion (f_{n+1} = -force, mu_{n+1} = -moment);
          * "lagrange": B qdd + C qd + g (report eqs. 28-30, Siciliano 7.42);
          * "lagrange_derivatives": B qdd + Bdot qd - 1/2 (d(qd^T B qd)/dq)^T + g
            (report eqs. 23-26), Bdot = sum_k dB/dq_k qd_k.
        """
        qs, batch = split(q, self.n)
        qds, b2 = split(qd, self.n, "qd")
        qdds, b3 = split(qdd, self.n, "qdd")
        if not (batch == b2 == b3):
            raise ValueError("q, qd and qdd must have the same shape")
        be = backend_for(batch)
        m = self.model
        if method == "newton_euler":
            tip = None if f_ext is None else self._tip(qs, f_ext, batch, be)
            return pack(rnea(m, qs, qds, qdds, be, tip), (self.n,), batch)
        if method not in ("lagrange", "lagrange_derivatives"):
            raise ValueError(f"unknown method {method!r}: 'newton_euler', 'lagrange' or 'lagrange_derivatives'")
        n = self.n
        B, dB, g, _ = mass_terms(m, qs, be, derivative=True, gravity=True)
        tau = [sum((B[i][j] * qdds[j] for j in range(n)), g[i]) for i in range(n)]
        if method == "lagrange":
            C = christoffel_matrix(dB, qds)
            tau = [tau[i] + sum((C[i][j] * qds[j] for j in range(n)), 0.0) for i in range(n)]
        else:
            Bd = bdot(dB, qds)
            grad = kinetic_gradient(dB, qds)
            tau = [tau[i] + sum((Bd[i][j] * qds[j] for j in range(n)), 0.0) - 0.5 * grad[i] for i in range(n)]
        for i in range(n):
            if m.viscous[i] or m.coulomb[i]:
                tau[i] = tau[i] + m.viscous[i] * qds[i] + m.coulomb[i] * be.sign(qds[i])
        if f_ext is not None:
            jt = self._jt_wrench(qs, f_ext, batch, be)
            tau = [tau[i] - jt[i] for i in range(n)]
        return pack(tau, (n,), batch)

    @_in_chunks
    def forward_dynamics(self, q: Any, qd: Any, tau: Any, f_ext: Any = None) -> np.ndarray:
        """qdd = B^-1 (tau - C qd - g - friction(qd) + J^T f_ext) (direct dynamics, Siciliano sec. 7.6); vectorised.

        ``f_ext`` as in :meth:`inverse_dynamics` (environment ON end-effector,
        base frame).  The bias C qd + g + friction - J^T f_ext is one NE pass
        with qdd = 0; B is solved by Cholesky, never inverted.
        """
        qs, batch = split(q, self.n)
        qds, b2 = split(qd, self.n, "qd")
        taus, b3 = split(tau, self.n, "tau")
        if not (batch == b2 == b3):
            raise ValueError("q, qd and tau must have the same shape")
        be = backend_for(batch)
        tip = None if f_ext is None else self._tip(qs, f_ext, batch, be)
        bias = rnea(self.model, qs, qds, [0.0] * self.n, be, tip)
        B = mass_terms(self.model, qs, be)[0]
        rhs = [taus[i] - bias[i] for i in range(self.n)]
        if batch is None:
            return np.array(solve_spd(B, rhs))
        Bm = pack([v for row in B for v in row], (self.n, self.n), batch)
        return np.linalg.solve(Bm, pack(rhs, (self.n,), batch)[..., None])[..., 0]
