"""What theory predicts for a scenario's steady state, beside what was measured.

Each prediction is computed from the robot model and the scenario's resolved
parameters (gains, wall), never copied from a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Prediction:
    rows: list = field(default_factory=list)   # (quantity, predicted, measured-key, tolerance)

    def compare(self, metrics: dict, cs, w) -> list:
        out = []
        for quantity, predicted, measure, tol in self.rows:
            measured = measure(metrics, cs, w)
            if measured is None:
                continue
            predicted = np.asarray(predicted, dtype=float)
            measured = np.asarray(measured, dtype=float)
            diff = float(np.max(np.abs(predicted - measured)))
            scale = max(float(np.max(np.abs(predicted))), 1e-12)
            out.append({'quantity': quantity, 'predicted': predicted.tolist(),
                        'measured': measured.tolist(), 'max_abs_difference': diff,
                        'agreement': f'{100.0 * diff / scale:.2f} % of the prediction'
                        + (' (within tolerance)' if diff <= tol * scale else ' (OUTSIDE tolerance)')})
        return out


def _final_measurement(m, cs, w):
    return None if cs is None else cs['measurement'][-1]


def predict(scenario, robot) -> Prediction | None:
    """The prediction for the scenario's law, or None where theory gives none here."""
    law = scenario.law
    c = scenario.controller
    p = Prediction()
    if law in ('joint_pd_gravity', 'joint_inverse_dynamics'):
        p.rows.append(('steady joint position [rad, m, rad] = q_desired', c['q_desired'],
                       _final_measurement, 1e-3))
        return p
    return None
