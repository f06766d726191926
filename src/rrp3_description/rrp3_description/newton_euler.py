"""Recursive Newton-Euler inverse dynamics with augmented links (Siciliano sec. 7.5).

Vectors are expressed in the current link frame: forward recursion for
velocities and accelerations (eqs. 7.107-7.111), backward recursion for forces
and moments and the joint forces (eqs. 7.112-7.114).  Augmented link i = link i plus the rotor of joint i+1 it carries (its mass at the origin
of frame i, its spin inertia about z_i); the rotors' relative spin enters
through the k_r terms of eqs. 7.111, 7.113 and 7.114.  Components are floats
or (N,) arrays (see :mod:`.batch`).
"""
from __future__ import annotations

from typing import Any, Sequence

from .batch import Backend
from .model import Model

__all__ = ["rnea", "mass_matrix_ne"]


def rnea(m: Model, q: Sequence[Any], qd: Sequence[Any], qdd: Sequence[Any], be: Backend,
         tip: Sequence[Any] | None = None, gravity: bool = True, friction: bool = True) -> list:
    """Joint forces tau (N m / N) for the motion (q, qd, qdd).

    ``tip``: the wrench the end-effector exerts on the environment (f_{n+1},
    mu_{n+1}), already expressed in frame n, moment about the origin of frame
    n, as 6 components; None for free motion.  ``gravity``: include g0.
    """
    n = m.n
    wx = wy = wz = 0.0          # omega_{i-1}, frame i-1
    dwx = dwy = dwz = 0.0       # omegadot_{i-1}
    ax, ay, az = m.acc0 if gravity else (0.0, 0.0, 0.0)   # pddot_{i-1} - g0
    cos, sin = be.cos, be.sin
    fwd = []
    for j in range(n):
        c_ = m.ne[j]
        n00, n01, n02, n10, n11, n12, n20, n21, n22 = c_.rot
        qj, qdj, qddj = q[j], qd[j], qdd[j]
        rotor_tau = c_.rotor * (dwz + c_.kr * qddj)      # k_r I_m omegadot_m^T z_m (eqs. 7.111, 7.114)
        if c_.revolute:
            vx, vy, vz = wx, wy, wz + qdj                       # omega_{i-1} + qd z0   (7.107)
            ux, uy, uz = dwx + qdj * wy, dwy - qdj * wx, dwz + qddj  # + qdd z0 + qd omega x z0 (7.108)
            c = cos(qj)
            s = sin(qj)
            vx, vy = c * vx + s * vy, c * vy - s * vx           # Rz(q)^T
            ux, uy = c * ux + s * uy, c * uy - s * ux
            bx, by, bz = c * ax + s * ay, c * ay - s * ax, az
            rx, ry, rz = c_.r
        else:
            vx, vy, vz = wx, wy, wz
            ux, uy, uz = dwx, dwy, dwz
            bx, by, bz = ax, ay, az + qddj                      # + ddot d z0 (7.109)
            zx, zy, zz = c_.z
            r0 = c_.r
            rx, ry, rz = r0[0] + qj * zx, r0[1] + qj * zy, r0[2] + qj * zz
        # rotate into frame i with rot^T
        wx, wy, wz = n00 * vx + n10 * vy + n20 * vz, n01 * vx + n11 * vy + n21 * vz, n02 * vx + n12 * vy + n22 * vz
        dwx, dwy, dwz = n00 * ux + n10 * uy + n20 * uz, n01 * ux + n11 * uy + n21 * uz, n02 * ux + n12 * uy + n22 * uz
        ax, ay, az = n00 * bx + n10 * by + n20 * bz, n01 * bx + n11 * by + n21 * bz, n02 * bx + n12 * by + n22 * bz
        # pddot_i = R^T pddot_{i-1} + omegadot x r + omega x (omega x r)  (7.109)
        ox, oy, oz = wy * rz - wz * ry, wz * rx - wx * rz, wx * ry - wy * rx
        ax = ax + dwy * rz - dwz * ry + wy * oz - wz * oy
        ay = ay + dwz * rx - dwx * rz + wz * ox - wx * oz
        az = az + dwx * ry - dwy * rx + wx * oy - wy * ox
        if not c_.revolute:                                     # + 2 ddot omega x z0 (Coriolis)
            k = 2.0 * qdj
            ax = ax + k * (wy * zz - wz * zy)
            ay = ay + k * (wz * zx - wx * zz)
            az = az + k * (wx * zy - wy * zx)
        cx, cy, cz = c_.com                                     # pddot_Ci  (7.110)
        ox, oy, oz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx
        acx = ax + dwy * cz - dwz * cy + wy * oz - wz * oy
        acy = ay + dwz * cx - dwx * cz + wz * ox - wx * oz
        acz = az + dwx * cy - dwy * cx + wx * oy - wy * ox
        fwd.append((wx, wy, wz, dwx, dwy, dwz, acx, acy, acz, rx, ry, rz, rotor_tau))
    if tip is None:
        fx = fy = fz = mx = my = mz = 0.0
    else:
        fx, fy, fz, mx, my, mz = tip
    tau = [0.0] * n
    for j in range(n - 1, -1, -1):
        c_ = m.ne[j]
        wx, wy, wz, dwx, dwy, dwz, acx, acy, acz, rx, ry, rz, rotor_tau = fwd[j]
        mass = c_.mass
        gx, gy, gz = fx + mass * acx, fy + mass * acy, fz + mass * acz    # f_i  (7.112)
        cx, cy, cz = c_.com
        ixx, iyy, izz, ixy, ixz, iyz = c_.inertia
        Iwx, Iwy, Iwz = ixx * wx + ixy * wy + ixz * wz, ixy * wx + iyy * wy + iyz * wz, ixz * wx + iyz * wy + izz * wz
        ex, ey, ez = rx + cx, ry + cy, rz + cz                  # r_{i-1,Ci}
        # mu_i (7.113)
        nx = (gz * ey - gy * ez) + mx + (fy * cz - fz * cy) + ixx * dwx + ixy * dwy + ixz * dwz + wy * Iwz - wz * Iwy
        ny = (gx * ez - gz * ex) + my + (fz * cx - fx * cz) + ixy * dwx + iyy * dwy + iyz * dwz + wz * Iwx - wx * Iwz
        nz = (gy * ex - gx * ey) + mz + (fx * cy - fy * cx) + ixz * dwx + iyz * dwy + izz * dwz + wx * Iwy - wy * Iwx
        if c_.next_rotor:                                        # k_r,i+1 I_m,i+1 (qdd z + qd omega x z)
            k = c_.next_rotor
            qdn = qd[j + 1]
            nx = nx + k * qdn * wy
            ny = ny - k * qdn * wx
            nz = nz + k * qdd[j + 1]
        zx, zy, zz = c_.z
        t = (nx * zx + ny * zy + nz * zz) if c_.revolute else (gx * zx + gy * zy + gz * zz)
        t = t + rotor_tau
        if friction and (c_.viscous or c_.coulomb):
            t = t + c_.viscous * qd[j] + c_.coulomb * be.sign(qd[j])
        tau[j] = t
        # rotate f_i, mu_i into frame i-1: R = Rz(q) rot  (rot v first)
        n00, n01, n02, n10, n11, n12, n20, n21, n22 = c_.rot
        fx, fy, fz = n00 * gx + n01 * gy + n02 * gz, n10 * gx + n11 * gy + n12 * gz, n20 * gx + n21 * gy + n22 * gz
        mx, my, mz = n00 * nx + n01 * ny + n02 * nz, n10 * nx + n11 * ny + n12 * nz, n20 * nx + n21 * ny + n22 * nz
        if c_.revolute:
            c = cos(q[j])
            s = sin(q[j])
            fx, fy = c * fx - s * fy, s * fx + c * fy
            mx, my = c * mx - s * my, s * mx + c * my
    return tau


def mass_matrix_ne(m: Model, q: Sequence[Any], be: Backend) -> list:
    """B(q) by unit accelerations (Walker & Orin's method): column j is the NE
    tau for qd = 0, qdd = e_j, without gravity and friction.

    Only the lower triangle is computed (b_ij, i >= j: joint i's force for a
    unit acceleration of joint j, the cheaper half once the constants are
    folded) and mirrored, so B is exactly symmetric.
    """
    n = m.n
    zero = [0.0] * n
    B = [[0.0] * n for _ in range(n)]
    for j in range(n):
        col = rnea(m, q, zero, [1.0 if k == j else 0.0 for k in range(n)], be, gravity=False, friction=False)
        for i in range(j, n):
            B[i][j] = B[j][i] = col[i]
    return B
