"""Helpers shared by the kernels: scalar vs. vectorised evaluation.

Every kernel is written once on *components* (3-vectors spelled out as x, y,
z).  A component is a Python float for one state (fast: no numpy call in the
inner loops) or a numpy array of shape (N,) for N states (vectorised), or a
traced symbol when :mod:`.codegen` specialises a kernel to a model.
"""
from __future__ import annotations

import math
from typing import Any, Callable, NamedTuple, Sequence

import numpy as np

__all__ = ["Backend", "SCALAR", "VECTOR", "split", "pack", "backend_for"]


def _sign(x: float) -> float:
    return (x > 0.0) - (x < 0.0)


def _relu(x: float) -> float:
    """x if x > 0 else 0 (NaN -> 0)."""
    return x if x > 0.0 else 0.0


def _relu_vector(x: Any) -> Any:
    return np.where(x > 0.0, x, 0.0)


def _positive(x: float, message: str) -> float:
    if x <= 0.0:
        raise ValueError(message)
    return x


def _unchecked(x: Any, message: str) -> Any:
    return x


class Backend(NamedTuple):
    """Elementwise functions for the component type.

    ``positive(x, message)`` returns x, raising ValueError(message) first if
    x <= 0 for one state (a pivot of an SPD solve); arrays are not checked,
    as np.linalg.solve does not check them. ``relu(x)``: x if x > 0, else 0
    (the elastic wall's one-sided force).
    """
    cos: Callable[[Any], Any]
    sin: Callable[[Any], Any]
    sign: Callable[[Any], Any]
    positive: Callable[[Any, str], Any] = _unchecked
    relu: Callable[[Any], Any] = _relu


SCALAR = Backend(math.cos, math.sin, _sign, _positive, _relu)
VECTOR = Backend(np.cos, np.sin, np.sign, _unchecked, _relu_vector)


def backend_for(batch: int | None) -> Backend:
    return SCALAR if batch is None else VECTOR


def split(x: Any, n: int, name: str = "q") -> tuple[list, int | None]:
    """Shape (n,) -> (list of n floats, None); shape (N, n) -> (n arrays (N,), N).

    The arrays are column views of ``x`` (no copy: the kernels never write
    into their inputs, and a transposed copy of a large batch costs more
    than the strided reads).
    """
    a = np.asarray(x, dtype=float)
    if a.ndim == 1 and a.shape[0] == n:
        return a.tolist(), None
    if a.ndim == 2 and a.shape[1] == n:
        return [a[:, k] for k in range(n)], a.shape[0]
    raise ValueError(f"{name} must have shape ({n},) or (N, {n}), got {a.shape}")


def pack(flat: Sequence[Any], shape: tuple[int, ...], batch: int | None) -> np.ndarray:
    """Components (row-major) -> array of ``shape`` or ``(batch,) + shape``."""
    if batch is None:
        return np.array(flat, dtype=float).reshape(shape)
    out = np.empty((batch, len(flat)))
    for k, v in enumerate(flat):
        out[:, k] = v
    return out.reshape((batch,) + shape)
