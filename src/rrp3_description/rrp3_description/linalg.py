"""Small linear-algebra helpers: damped least squares and a pure-Python SPD solve."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["damped_least_squares", "solve_spd"]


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
