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


def damped_period(t: np.ndarray, x: np.ndarray, x_final: float) -> float:
    """The damped period [s] of a step response x (N,) about its final value:
    twice the time between its first two crossings of x_final (zeros of
    exp(-zeta w t) sin(w_d t + phi) are pi / w_d apart; later crossings drown
    in rounding). NaN with fewer than two crossings."""
    s = np.sign(x - x_final)
    k = np.nonzero(s[1:] * s[:-1] < 0)[0][:2]
    if len(k) < 2:
        return float('nan')
    tc = t[k] + (t[k + 1] - t[k]) * (x_final - x[k]) / (x[k + 1] - x[k])   # interpolated
    return float(2.0 * (tc[1] - tc[0]))


def steady(x: np.ndarray, fraction: float = 0.1) -> np.ndarray:
    """Mean over the last `fraction` of the samples."""
    k = max(1, int(len(x) * fraction))
    return np.mean(x[-k:], axis=0)


def peak_abs(x: np.ndarray) -> np.ndarray:
    """Per component, the largest |x|."""
    return np.max(np.abs(x), axis=0)
