"""Component-level kinematic kernels on the DH chain (floats or (N,) arrays).

Frames (Siciliano eqs. 2.50-2.52, standard DH): with the constant row
N_j = Rz(theta_j) Tz(d_j) Tx(a_j) Rx(alpha_j), link j+1's frame is
T_{j+1} = T_j Rz(q_j) N_j (revolute) or T_j Tz(q_j) N_j (prismatic), because
Rz(q) and Tz(q) commute with Rz(theta) Tz(d).
"""
from __future__ import annotations

from typing import Any, Sequence

from .batch import Backend
from .model import Model

__all__ = ["frames_flat", "jacobian_columns", "jacobian_dot_columns"]


def _compose(r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz, row):
    n00, n01, n02, n10, n11, n12, n20, n21, n22, t0, t1, t2 = row
    return (r00 * n00 + r01 * n10 + r02 * n20, r00 * n01 + r01 * n11 + r02 * n21, r00 * n02 + r01 * n12 + r02 * n22,
            r10 * n00 + r11 * n10 + r12 * n20, r10 * n01 + r11 * n11 + r12 * n21, r10 * n02 + r11 * n12 + r12 * n22,
            r20 * n00 + r21 * n10 + r22 * n20, r20 * n01 + r21 * n11 + r22 * n21, r20 * n02 + r21 * n12 + r22 * n22,
            px + r00 * t0 + r01 * t1 + r02 * t2, py + r10 * t0 + r11 * t1 + r12 * t2,
            pz + r20 * t0 + r21 * t1 + r22 * t2)


def frames_flat(m: Model, q: Sequence[Any], be: Backend) -> list[tuple]:
    """Flat transforms base_link -> frame k for k = 0..n, then -> end-effector.

    Returns n + 2 flat 12-tuples (see :mod:`.model`), all in base_link.
    """
    T = m.base
    out = [T]
    for j in range(m.n):
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = T
        qj = q[j]
        if m.revolute[j]:                       # T Rz(q): mixes columns 0 and 1
            c = be.cos(qj)
            s = be.sin(qj)
            r00, r01 = c * r00 + s * r01, c * r01 - s * r00
            r10, r11 = c * r10 + s * r11, c * r11 - s * r10
            r20, r21 = c * r20 + s * r21, c * r21 - s * r20
        else:                                   # T Tz(q): moves along column 2
            px = px + qj * r02
            py = py + qj * r12
            pz = pz + qj * r22
        T = _compose(r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz, m.rows[j])
        out.append(T)
    out.append(_compose(*T, m.ee))
    return out


def jacobian_columns(m: Model, F: list[tuple], point: tuple) -> tuple[list, list]:
    """Geometric Jacobian columns for a point (Siciliano eq. 3.30).

    Returns (P, A): P[j] = z_j x (point - o_j) or z_j, A[j] = z_j or 0 for
    revolute / prismatic joint j; 3-tuples in base_link.  ``F`` from
    :func:`frames_flat`.
    """
    x, y, z = point
    P, A = [], []
    for j in range(m.n):
        T = F[j]
        zx, zy, zz = T[2], T[5], T[8]
        if m.revolute[j]:
            dx, dy, dz = x - T[9], y - T[10], z - T[11]
            P.append((zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx))
            A.append((zx, zy, zz))
        else:
            P.append((zx, zy, zz))
            A.append(None)
    return P, A


def jacobian_dot_columns(m: Model, P: list, A: list, qd: Sequence[Any]) -> tuple[list, list]:
    """Time derivative of the Jacobian columns along qd, analytically.

    Uses dP_j/dq_k = A_min(j,k) x P_max(j,k) and dA_j/dq_k = A_k x A_j (k < j),
    so dP_j/dt = w_j x P_j + A_j x v_j with w_j = sum_{k<j} A_k qd_k (the
    angular velocity of frame j) and v_j = sum_{k>=j} P_k qd_k.
    Returns (Pdot, Adot) as lists of 3-tuples (None for zero columns).
    """
    n = m.n
    vx = vy = vz = 0.0
    V = [None] * n                               # suffix sums v_j
    for j in range(n - 1, -1, -1):
        px, py, pz = P[j]
        vx, vy, vz = vx + px * qd[j], vy + py * qd[j], vz + pz * qd[j]
        V[j] = (vx, vy, vz)
    wx = wy = wz = 0.0
    Pd, Ad = [], []
    for j in range(n):
        px, py, pz = P[j]
        dx = wy * pz - wz * py
        dy = wz * px - wx * pz
        dz = wx * py - wy * px
        a = A[j]
        if a is not None:
            ax, ay, az = a
            v0, v1, v2 = V[j]
            dx, dy, dz = dx + ay * v2 - az * v1, dy + az * v0 - ax * v2, dz + ax * v1 - ay * v0
            Ad.append((wy * az - wz * ay, wz * ax - wx * az, wx * ay - wy * ax))
            wx, wy, wz = wx + ax * qd[j], wy + ay * qd[j], wz + az * qd[j]
        else:
            Ad.append(None)
        Pd.append((dx, dy, dz))
    return Pd, Ad
