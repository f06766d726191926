"""The wrist force/torque sensor model: optional noise and first-order filter.

Both are off by default (noise_std = 0, filter_cutoff = 0). The noise is
Gaussian with a seeded generator, so a run stays reproducible; the filter is
the exact discretisation of a first-order low-pass of cut-off f_c [Hz]:

    y_k = y_{k-1} + a (x_k - y_{k-1}),   a = 1 - exp(-2 pi f_c h)
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np


class ForceSensor:
    """Measures a 3-force [N]; stateful (the filter), deterministic (the seed)."""

    def __init__(self, step_s: float, noise_std: float = 0.0, filter_cutoff: float = 0.0,
                 seed: int = 0) -> None:
        if noise_std < 0.0 or not math.isfinite(noise_std):
            raise ValueError(f'ft_sensor.noise_std must be finite and >= 0 N, got {noise_std}')
        if filter_cutoff < 0.0 or not math.isfinite(filter_cutoff):
            raise ValueError(f'ft_sensor.filter_cutoff must be finite and >= 0 Hz, got {filter_cutoff}')
        self.noise_std = float(noise_std)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * filter_cutoff * step_s) if filter_cutoff > 0 else 1.0
        self._rng = np.random.default_rng(int(seed))
        self._y: Optional[np.ndarray] = None

    def measure_components(self, force: Optional[tuple]) -> tuple:
        """measure() of a force given as 3 floats (None: no contact, zeros),
        as a tuple of 3 floats; without noise and filter the force itself
        (what measure returns then), without an array."""
        if self.noise_std == 0.0 and self.alpha >= 1.0:
            return (0.0, 0.0, 0.0) if force is None else (float(force[0]), float(force[1]),
                                                         float(force[2]))
        f = self.measure(np.zeros(3) if force is None else np.array(force, dtype=float)).tolist()
        return (f[0], f[1], f[2])

    def measure(self, force: np.ndarray) -> np.ndarray:
        """The sensor's reading of the true force [N]."""
        x = force + self._rng.normal(0.0, self.noise_std, 3) if self.noise_std > 0.0 else force
        if self.alpha >= 1.0:
            return x
        self._y = x.copy() if self._y is None else self._y + self.alpha * (x - self._y)
        return self._y
