"""Metrics of a run: pure functions of time series (numpy, vectorised)."""
from __future__ import annotations

import numpy as np


def final_error(e: np.ndarray) -> float:
    """Norm of the last error sample (same unit as e)."""
    return float(np.linalg.norm(e[-1]))


def rms_error(e: np.ndarray) -> float:
    """Root mean square over the run of the error's norm."""
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))


def settling_time(t: np.ndarray, e: np.ndarray, band: float = 0.02, floor: float = 1e-4) -> float:
    """Time after which ||e|| stays within band * max ||e|| (but not below floor).

    NaN if it never settles within the run.
    """
    n = np.linalg.norm(e, axis=1)
    tol = max(band * float(np.max(n)), floor)
    outside = np.nonzero(n > tol)[0]
    if len(outside) == 0:
        return float(t[0])
    k = outside[-1] + 1
    return float(t[k]) if k < len(t) else float('nan')


def overshoot_percent(x: np.ndarray, x_final: np.ndarray | None = None) -> np.ndarray:
    """Per component: the largest excursion past the final value, in % of the move.

    x: (N, d) measured trajectory; the move is from x[0] to x_final (default x[-1]).
    Components that did not move (|move| < 1e-9) give 0.
    """
    xf = x[-1] if x_final is None else x_final
    move = xf - x[0]
    past = (x - xf) * np.sign(move)
    peak = np.max(past, axis=0)
    with np.errstate(divide='ignore', invalid='ignore'):
        out = np.where(np.abs(move) > 1e-9, 100.0 * np.maximum(peak, 0.0) / np.abs(move), 0.0)
    return out


def steady(x: np.ndarray, fraction: float = 0.1) -> np.ndarray:
    """Mean over the last `fraction` of the samples."""
    k = max(1, int(len(x) * fraction))
    return np.mean(x[-k:], axis=0)


def peak_abs(x: np.ndarray) -> np.ndarray:
    """Per component, the largest |x|."""
    return np.max(np.abs(x), axis=0)
