"""Small linear-algebra helpers: damped least squares and pure-Python SPD solves."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .batch import SCALAR, Backend

__all__ = ["damped_least_squares", "solve_spd", "solve_spd_ldl"]


def damped_least_squares(J: np.ndarray, v: np.ndarray, damping: float) -> np.ndarray:
    """Damped least-squares solution of J x = v (Siciliano sec. 3.7, damped least squares).

    Minimises |J x - v|^2 + damping^2 |x|^2, which stays bounded near
    singularities where the plain (pseudo-)inverse blows up:

        x = J^T (J J^T + damping^2 I)^-1 v      when J has no more rows than columns,
        x = (J^T J + damping^2 I)^-1 J^T v      otherwise (same x, smaller system).

    J: (m, n); v: (m,) or (m, k); damping (lambda) >= 0 in the units of v/x.
    With damping = 0 and a rank-deficient J the solve fails (LinAlgError).
    """
    J = np.asarray(J, dtype=float)
    v = np.asarray(v, dtype=float)
    if J.ndim != 2 or v.shape[0] != J.shape[0]:
        raise ValueError(f"J must be (m, n) and v (m,) or (m, k); got {J.shape} and {v.shape}")
    if damping < 0 or not math.isfinite(damping):
        raise ValueError(f"damping must be finite and >= 0, got {damping!r}")
    m, n = J.shape
    lam2 = damping * damping
    if m <= n:
        return J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(m), v)
    return np.linalg.solve(J.T @ J + lam2 * np.eye(n), J.T @ v)


def solve_spd(A: Sequence[Sequence[float]], b: Sequence[float]) -> list[float]:
    """Solve A x = b for a small symmetric positive definite A (Cholesky, pure Python).

    Cheaper than np.linalg.solve for 3x3; raises ValueError if A is not PD.
    """
    n = len(b)
    L = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = A[i][j]
            for k in range(j):
                s -= L[i][k] * L[j][k]
            if i == j:
                if s <= 0.0:
                    raise ValueError("matrix is not positive definite")
                L[i][i] = math.sqrt(s)
            else:
                L[i][j] = s / L[j][j]
    y = [0.0] * n
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= L[i][k] * y[k]
        y[i] = s / L[i][i]
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, n):
            s -= L[k][i] * x[k]
        x[i] = s / L[i][i]
    return x


def solve_spd_ldl(A: Sequence[Sequence[Any]], b: Sequence[Any], be: Backend = SCALAR) -> list:
    """Solve A x = b for a small SPD A by A = L D L^T (no square roots), on components.

    Uses only A's lower triangle.  The entries are floats, (N,) arrays (N
    systems at once) or traced values (:mod:`.codegen`).  The pivots d_i are
    Cholesky's squared diagonal, so ``be.positive`` raises the same error as
    :func:`solve_spd` for one state that is not positive definite.
    """
    n = len(b)
    L: list[list[Any]] = [[0.0] * n for _ in range(n)]
    E: list[list[Any]] = [[0.0] * n for _ in range(n)]     # E[j][i] = L[j][i] d[i]
    d: list[Any] = [0.0] * n
    for j in range(n):
        s = A[j][j]
        for i in range(j):
            e = A[j][i]
            for k in range(i):
                e = e - E[j][k] * L[i][k]
            E[j][i] = e
            L[j][i] = e / d[i]
            s = s - e * L[j][i]
        d[j] = be.positive(s, "matrix is not positive definite")
    y = list(b)
    for i in range(n):
        for k in range(i):
            y[i] = y[i] - L[i][k] * y[k]
    x: list[Any] = [0.0] * n
    for i in range(n - 1, -1, -1):
        v = y[i] / d[i]
        for k in range(i + 1, n):
            v = v - L[k][i] * x[k]
        x[i] = v
    return x
