"""Lagrangian dynamics from the partial Jacobians (Siciliano sec. 7.1-7.3).

B(q) = sum over bodies of m J_P^T J_P + J_O^T R I R^T J_O (eq. 7.32), the
bodies being the links and the rotors (rotor of joint j: on link j-1 at the
origin of frame j-1, mass m_m, spin-only inertia I_m z z^T, angular velocity
omega_{j-1} + k_r qd_j z_{j-1}, sec. 7.1.2).  dB/dq is analytic through the
partial Jacobians (no finite differences):

    dP_j/dq_k = A_min(j,k) x P_max(j,k)       (linear columns, base frame)
    du_j/dq_k = u_j x u_k  for j <= k < link  (angular columns in the body frame)

C(q, qd) from the Christoffel symbols (eq. 7.45), g(q) from eq. 7.39.
All kernels work on components, floats or (N,) arrays (see :mod:`.batch`).
"""
from __future__ import annotations

from typing import Any, Sequence

from .chain import frames_flat
from .model import Model

__all__ = ["mass_terms", "christoffel_matrix", "bdot", "kinetic_gradient"]


def mass_terms(m: Model, q: Sequence[Any], be, *, derivative: bool = False, gravity: bool = False,
               inertia: bool = True) -> tuple[list, list | None, list | None, Any]:
    """B(q), dB/dq, g(q) and U(q) as nested lists of components.

    Returns (B, dB, g, U): B[j][l]; dB[k][j][l] = d b_jl / d q_k (or None);
    g[j] = -sum m g0^T P_j (N m or N, or None); U = -sum m g0^T p_C (J, or None).
    """
    n = m.n
    F = frames_flat(m, q, be)
    Z = [(T[2], T[5], T[8]) for T in F]
    B = [[0.0] * n for _ in range(n)]
    dB = [[[0.0] * n for _ in range(n)] for _ in range(n)] if derivative else None
    g = [0.0] * n if gravity else None
    U = 0.0
    gx, gy, gz = m.gravity
    rev = m.revolute
    for b in m.bodies:
        L = b.frame
        T = F[L]
        r00, r01, r02, r10, r11, r12, r20, r21, r22, px, py, pz = T
        cx, cy, cz = b.com
        X = (px + r00 * cx + r01 * cy + r02 * cz, py + r10 * cx + r11 * cy + r12 * cz,
             pz + r20 * cx + r21 * cy + r22 * cz)
        P: list = []
        Uc: list = []
        for j in range(L):
            zx, zy, zz = Z[j]
            if rev[j]:
                o = F[j]
                dx, dy, dz = X[0] - o[9], X[1] - o[10], X[2] - o[11]
                P.append((zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx))
                Uc.append((r00 * zx + r10 * zy + r20 * zz, r01 * zx + r11 * zy + r21 * zz,
                           r02 * zx + r12 * zy + r22 * zz))
            else:
                P.append((zx, zy, zz))
                Uc.append(None)
        if b.gear:
            Uc.append((0.0, 0.0, b.gear))        # rotor spin column, constant in the body frame
        mass = b.mass
        if gravity:
            U = U - mass * (gx * X[0] + gy * X[1] + gz * X[2])
            for j in range(L):
                pj = P[j]
                g[j] = g[j] - mass * (gx * pj[0] + gy * pj[1] + gz * pj[2])
        if not inertia:
            continue
        ixx, iyy, izz, ixy, ixz, iyz = b.inertia
        IU = [None if u is None else (ixx * u[0] + ixy * u[1] + ixz * u[2], ixy * u[0] + iyy * u[1] + iyz * u[2],
                                      ixz * u[0] + iyz * u[1] + izz * u[2]) for u in Uc]
        nc = len(Uc)
        for j in range(nc):
            uj, pj = Uc[j], (P[j] if j < L else None)
            for l in range(j, nc):
                ul, pl = Uc[l], (P[l] if l < L else None)
                v = 0.0
                if pj is not None and pl is not None:
                    v = mass * (pj[0] * pl[0] + pj[1] * pl[1] + pj[2] * pl[2])
                if uj is not None and ul is not None:
                    w = IU[l]
                    v = v + uj[0] * w[0] + uj[1] * w[1] + uj[2] * w[2]
                B[j][l] = B[j][l] + v
        if not derivative:
            continue
        for k in range(L):
            # dP_j/dq_k and du_j/dq_k for this body
            dP = []
            for j in range(L):
                lo, hi = (j, k) if j <= k else (k, j)
                a = Z[lo] if rev[lo] else None
                if a is None:
                    dP.append(None)
                else:
                    ph = P[hi]
                    dP.append((a[1] * ph[2] - a[2] * ph[1], a[2] * ph[0] - a[0] * ph[2], a[0] * ph[1] - a[1] * ph[0]))
            uk = Uc[k]
            dU = []
            for j in range(nc):
                uj = Uc[j]
                if j > k or uj is None or uk is None:
                    dU.append(None)
                else:
                    dU.append((uj[1] * uk[2] - uj[2] * uk[1], uj[2] * uk[0] - uj[0] * uk[2],
                               uj[0] * uk[1] - uj[1] * uk[0]))
            dBk = dB[k]
            for j in range(nc):
                for l in range(j, nc):
                    v = 0.0
                    if j < L and l < L:
                        a, pl = dP[j], P[l]
                        if a is not None:
                            v = v + mass * (a[0] * pl[0] + a[1] * pl[1] + a[2] * pl[2])
                        a, pj = dP[l], P[j]
                        if a is not None:
                            v = v + mass * (a[0] * pj[0] + a[1] * pj[1] + a[2] * pj[2])
                    a, w = dU[j], IU[l]
                    if a is not None and w is not None:
                        v = v + a[0] * w[0] + a[1] * w[1] + a[2] * w[2]
                    a, w = dU[l], IU[j]
                    if a is not None and w is not None:
                        v = v + a[0] * w[0] + a[1] * w[1] + a[2] * w[2]
                    dBk[j][l] = dBk[j][l] + v
    for j in range(n):
        for l in range(j):
            B[j][l] = B[l][j]
            if derivative:
                for k in range(n):
                    dB[k][j][l] = dB[k][l][j]
    return B, dB, g, (U if gravity else None)


def christoffel_matrix(dB: list, qd: Sequence[Any]) -> list:
    """C(q, qd) with c_ij = sum_k c_ijk qd_k, c_ijk = 1/2 (db_ij/dq_k + db_ik/dq_j - db_jk/dq_i)
    (Siciliano eq. 7.45)."""
    n = len(qd)
    C = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(n):
            v = 0.0
            for k in range(n):
                v = v + 0.5 * (dB[k][i][j] + dB[j][i][k] - dB[i][j][k]) * qd[k]
            C[i][j] = v
    return C


def bdot(dB: list, qd: Sequence[Any]) -> list:
    """Bdot = sum_k dB/dq_k qd_k."""
    n = len(qd)
    return [[sum((dB[k][i][j] * qd[k] for k in range(n)), 0.0) for j in range(n)] for i in range(n)]


def kinetic_gradient(dB: list, qd: Sequence[Any]) -> list:
    """(d(qd^T B qd)/dq)^T: entry k is qd^T dB/dq_k qd."""
    n = len(qd)
    return [sum((qd[i] * dB[k][i][j] * qd[j] for i in range(n) for j in range(n)), 0.0) for k in range(n)]
