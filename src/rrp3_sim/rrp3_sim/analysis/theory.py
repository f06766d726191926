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


def _steady_force(m, cs, w):
    return m.get('force', {}).get('steady_measured')


def _along(f, f_d, n):
    """The force error f_d - f along n (None when f was not measured)."""
    return None if f is None else float((f_d - np.asarray(f, dtype=float)) @ n)


def _wall(sim: dict):
    n = np.asarray(sim['wall.normal'], dtype=float)
    n = n / np.linalg.norm(n)
    return np.asarray(sim['wall.point'], dtype=float), n, float(sim['wall.stiffness'])


def compliance_equilibrium(kp_matrix: np.ndarray, x_d, x_r, n, k: float):
    """x_e = (K_P + K n n^T)^-1 (K_P x_d + K n n^T x_r) and the wall's force on the
    end-effector K n n^T (x_r - x_e) (Siciliano sec. 9.2, the springs in series)."""
    kw = k * np.outer(n, n)
    x_e = np.linalg.solve(kp_matrix + kw, kp_matrix @ np.asarray(x_d) + kw @ x_r)
    return x_e, kw @ (x_r - x_e)


def predict(scenario, robot) -> Prediction | None:
    """The prediction for the scenario's law, or None where theory gives none here."""
    law = scenario.law
    c = scenario.controller
    p = Prediction()
    if law in ('joint_pd_gravity', 'joint_inverse_dynamics'):
        p.rows.append(('steady joint position [rad, m, rad] = q_desired', c['q_desired'],
                       _final_measurement, 1e-3))
        return p
    if law in ('operational_pd_gravity', 'operational_inverse_dynamics'):
        from rrp3_description import UnreachableError
        x_d = np.asarray(c['x_desired'], dtype=float)
        try:
            robot.ik(x_d)
        except UnreachableError:
            # Above the workspace: the arm stops at its top (link 3 vertical),
            # under the target; the error left is the height it cannot reach.
            q_top = np.array([0.0, 0.5 * (robot.lower[1] + robot.upper[1]), np.pi / 2])
            z_top = float(robot.ee_position(q_top)[2])
            if x_d[2] <= z_top:
                return None
            p.rows.append(('steady position under an unreachable target [m] = (x_d, y_d, z_top)',
                           [x_d[0], x_d[1], z_top], _final_measurement, 0.05))
            return p
        p.rows.append(('steady end-effector position [m] = x_desired', x_d,
                       _final_measurement, 1e-3))
        return p
    if not scenario.simulator.get('wall.enabled'):
        return None
    x_r, n, k = _wall(scenario.simulator)
    if law == 'compliance':
        kp = np.diag(np.asarray(c['kp'], dtype=float))
        if c['compliance_mode'] == 'active':
            r_d = np.asarray(c['orientation_desired'], dtype=float).reshape(3, 3)
            kp = r_d @ kp @ r_d.T
        x_e, f_e = compliance_equilibrium(kp, c['x_desired'], x_r, n, k)
        p.rows.append(('equilibrium x_e = (K_P + K)^-1 (K_P x_d + K x_r) [m]', x_e,
                       _final_measurement, 0.01))
        p.rows.append(('contact force K (x_r - x_e) [N]', f_e, _steady_force, 0.01))
        return p
    f_d = np.asarray(c['f_desired'], dtype=float)
    if law == 'force_inner_position' and not np.any(np.asarray(c['ki'], dtype=float) > 0):
        kf = float(np.asarray(c['kf'], dtype=float) @ np.abs(n))
        err = (float(f_d @ n) - k * float((x_r - np.asarray(c['x_desired'])) @ n)) / (1.0 + kf * k)
        p.rows.append(('steady force with C_F = K_F: f_d - err n, err = (f_d.n - K (x_r - x_d).n) '
                       '/ (1 + K_F K) [N]', f_d - err * n, _steady_force, 0.01))
        p.rows.append(('steady force error along n, err = (f_d.n - K (x_r - x_d).n) / (1 + K_F K) '
                       '[N]', err, lambda m, cs, w: _along(_steady_force(m, cs, w), f_d, n), 0.01))
        return p
    if law in ('force_inner_position', 'force_inner_velocity', 'parallel_force_position'):
        p.rows.append(('steady force = f_desired (integral action / velocity loop) [N]', f_d,
                       _steady_force, 0.01))
        if law == 'parallel_force_position':
            x_d = np.asarray(c['x_desired'], dtype=float)
            plane = np.eye(3) - np.outer(n, n)
            x = plane @ x_d + n * (float(x_r @ n) - float(f_d @ n) / k)
            p.rows.append(('steady position: x_d in the wall plane, x_r.n - f_d.n / K along n [m]',
                           x, _final_measurement, 0.01))
        return p
    return None
