"""Forward kinematics, geometric and analytical (ZYZ) Jacobians and their time
derivatives (Siciliano et al., ch. 2-3).

Every function takes the precomputed :class:`~.model.Model`.  ``fk``,
``frames``, ``ee_position`` and ``jacobian`` accept q of shape (n,) or (N, n)
(vectorised, returning a leading N axis); the others take one state.
These are the generic kernels of :mod:`.kernels` (the Robot runs their
generated, specialised form) plus the ZYZ representation.
Units: m, rad; twists [linear m/s; angular rad/s] in base_link.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from .batch import SCALAR, backend_for, pack, split
from . import kernels
from .chain import frames_flat
from .errors import RepresentationSingularityError
from .model import Model

__all__ = ["quaternion", "fk", "frames", "ee_position", "jacobian", "jacobian_dot", "zyz", "zyz_T",
           "analytical_jacobian", "analytical_jacobian_dot"]


def _homogeneous(T: tuple, batch: int | None) -> np.ndarray:
    flat = (T[0], T[1], T[2], T[9], T[3], T[4], T[5], T[10], T[6], T[7], T[8], T[11], 0.0, 0.0, 0.0, 1.0)
    return pack(flat, (4, 4), batch)


def frames(m: Model, q: Any) -> list[np.ndarray]:
    """[T_base, T_0, T_1, ..., T_n, T_ee]: 4x4 (or (N,4,4)) poses of the DH frames in base_link."""
    qs, batch = split(q, m.n)
    F = frames_flat(m, qs, backend_for(batch))
    return [_homogeneous((1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), batch)] + \
        [_homogeneous(T, batch) for T in F]


def fk(m: Model, q: Any) -> np.ndarray:
    """T_be(q), base_link -> end-effector (report eq. 3); (4,4) or (N,4,4)."""
    qs, batch = split(q, m.n)
    return pack(kernels.fk(m, backend_for(batch), qs), (4, 4), batch)


def ee_position(m: Model, q: Any) -> np.ndarray:
    """End-effector position in base_link, m; (3,) or (N,3)."""
    qs, batch = split(q, m.n)
    return pack(kernels.ee_position(m, backend_for(batch), qs), (3,), batch)


def jacobian(m: Model, q: Any) -> np.ndarray:
    """Geometric Jacobian at the end-effector point (Siciliano eq. 3.30).

    6 x n, rows [linear; angular], base_link: v_e = J[:3] qd (m/s),
    omega_e = J[3:] qd (rad/s).  Shape (6,n) or (N,6,n).
    """
    qs, batch = split(q, m.n)
    return pack(kernels.jacobian(m, backend_for(batch), qs), (6, m.n), batch)


def jacobian_dot(m: Model, q: Any, qd: Any) -> np.ndarray:
    """dJ/dt of the geometric Jacobian along qd (analytic, no finite differences).

    ``a_e = J qdd + Jdot qd`` (Siciliano sec. 3.6 and 7.8).  Shape (6, n).
    """
    qs, _ = split(q, m.n)
    qds, _ = split(qd, m.n, "qd")
    return pack(kernels.jacobian_dot(m, SCALAR, qs, qds), (6, m.n), None)


def zyz(R: np.ndarray) -> np.ndarray:
    """ZYZ Euler angles (phi, theta, psi) of a rotation matrix, rad.

    Siciliano eq. 2.19, the branch theta in (0, pi) (sin(theta) > 0):
    phi = atan2(r23, r13), theta = atan2(sqrt(r13^2 + r23^2), r33),
    psi = atan2(r32, -r31).  At sin(theta) = 0 only phi + psi (or phi - psi)
    is defined; the formula then returns its atan2(0, 0) = 0 values.
    """
    R = np.asarray(R, dtype=float)
    r13, r23, r33, r31, r32 = R[0, 2], R[1, 2], R[2, 2], R[2, 0], R[2, 1]
    return np.array([math.atan2(r23, r13), math.atan2(math.hypot(r13, r23), r33), math.atan2(r32, -r31)])


def zyz_T(phi: np.ndarray) -> np.ndarray:
    """T(phi) of Siciliano eq. 3.64: omega = T(phi) phidot for ZYZ angles."""
    f, t = phi[0], phi[1]
    cf, sf, ct, st = math.cos(f), math.sin(f), math.cos(t), math.sin(t)
    return np.array([[0.0, -sf, cf * st], [0.0, cf, sf * st], [1.0, 0.0, ct]])


def _zyz_T_inv(phi: np.ndarray) -> np.ndarray:
    f, t = phi[0], phi[1]
    st = math.sin(t)
    if abs(st) < 1e-12:
        raise RepresentationSingularityError(
            f"ZYZ representation singular: sin(theta) = {st:.3g} (theta = {t:.6g} rad); "
            "the analytical Jacobian does not exist here")
    cf, sf, cot = math.cos(f), math.sin(f), math.cos(t) / st
    return np.array([[-cf * cot, -sf * cot, 1.0], [-sf, cf, 0.0], [cf / st, sf / st, 0.0]])


def analytical_jacobian(m: Model, q: Any) -> np.ndarray:
    """Analytical Jacobian for x = [p; phi_zyz(R_be)] (Siciliano eqs. 3.64-3.66).

    J_A = [J_P; T(phi)^-1 J_O], 6 x n.  Raises RepresentationSingularityError
    where sin(theta) = 0 (for this arm: cos q3 = 0).
    """
    T = fk(m, q)
    J = jacobian(m, q)
    Ti = _zyz_T_inv(zyz(T[:3, :3]))
    return np.vstack([J[:3], Ti @ J[3:]])


def analytical_jacobian_dot(m: Model, q: Any, qd: Any) -> np.ndarray:
    """d/dt of the analytical Jacobian along qd (6 x n).

    Lower block: d(T^-1)/dt J_O + T^-1 Jdot_O with d(T^-1)/dt = -T^-1 Tdot T^-1
    and Tdot = dT/dphi phidot + dT/dtheta thetadot, phidot = T^-1 omega.
    """
    T = fk(m, q)
    J = jacobian(m, q)
    Jd = jacobian_dot(m, q, qd)
    phi = zyz(T[:3, :3])
    Ti = _zyz_T_inv(phi)
    rates = Ti @ (J[3:] @ np.asarray(qd, dtype=float))
    f, t = phi[0], phi[1]
    cf, sf, ct, st = math.cos(f), math.sin(f), math.cos(t), math.sin(t)
    dT_df = np.array([[0.0, -cf, -sf * st], [0.0, -sf, cf * st], [0.0, 0.0, 0.0]])
    dT_dt = np.array([[0.0, 0.0, cf * ct], [0.0, 0.0, sf * ct], [0.0, 0.0, -st]])
    Tdot = dT_df * rates[0] + dT_dt * rates[1]
    lower = -Ti @ Tdot @ Ti @ J[3:] + Ti @ Jd[3:]
    return np.vstack([Jd[:3], lower])


def quaternion(T) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the rotation block of a pose T given row-major as a flat
    sequence (T[0:4], T[4:8], T[8:12] its first three rows, as the fk kernel
    returns it), by Shepperd's method."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        w, x, y, z = 0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        w, x, y, z = (r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        w, x, y, z = (r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        w, x, y, z = (r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s
    return float(x), float(y), float(z), float(w)
