"""What theory predicts for a scenario's steady state, beside what was measured.

Each prediction is computed from the robot model and the scenario's resolved
parameters (gains, wall), never copied from a run.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spaces import joint_units, law_axes, task_axes, unit_list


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


def _mismatch(scenario) -> bool:
    """Whether the controller's model differs from the plant's (B, g at a few states)."""
    believed, actual = _models(scenario)
    u = np.random.default_rng(0).uniform(0.0, 1.0, (8, believed.n))
    qs = believed.lower + u * (believed.upper - believed.lower)
    return not (np.allclose(believed.mass_matrix(qs), actual.mass_matrix(qs))
                and np.allclose(believed.gravity(qs), actual.gravity(qs)))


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


def second_order_step(md: float, kd: float, kp: float):
    """(overshoot fraction, damped period [s]) of M_d s'' + K_D s' + K_P s = K_P step
    (underdamped): exp(-zeta pi / sqrt(1 - zeta^2)), 2 pi / (w_n sqrt(1 - zeta^2))."""
    wn = np.sqrt(kp / md)
    zeta = kd / (2.0 * np.sqrt(kp * md))
    if zeta >= 1.0:
        return 0.0, float('nan')
    root = np.sqrt(1.0 - zeta * zeta)
    return float(np.exp(-zeta * np.pi / root)), float(2.0 * np.pi / (wn * root))


def inverse_dynamics_steady_error(believed, actual, q_d, kp, iterations: int = 100):
    """The rest error e = q_d - q of joint_inverse_dynamics on a wrong model: at rest
    B^(q) K_P e + g^(q) = g(q), so e = K_P^-1 B^^-1(q) (g(q) - g^(q)) at q = q_d - e
    (fixed point; at the target to first order). believed/actual: the two Robots."""
    q_d, kp = np.asarray(q_d, dtype=float), np.asarray(kp, dtype=float)
    e = np.zeros_like(q_d)
    for _ in range(iterations):
        q = q_d - e
        e = np.linalg.solve(believed.mass_matrix(q), actual.gravity(q) - believed.gravity(q)) / kp
    return e


def _models(scenario):
    """(the controller's model, the plant's model) of a scenario."""
    from rrp3_ros.validation import robot_of
    c, s = scenario.controller, scenario.simulator
    return robot_of(c, c['payload_mass']), robot_of(s, s['payload_mass'])


def _position_axes(c: dict) -> tuple:
    """The base-frame axes a task-space law controls (its task_axes; default x, y, z)."""
    return law_axes(c)


def _axes_name(axes) -> str:
    return ', '.join('xyz'[a] for a in axes)


def _final_position(axes, c: dict):
    """The last measured end-effector position on these axes (from the task state's
    components, spaces.task_axes), None without a controller state."""
    def measure(m, cs, w):
        if cs is None:
            return None
        last = cs['measurement'][-1]
        have = task_axes(c, len(last)).axes
        if not set(axes) <= set(have):
            return None
        return [last[have.index(a)] for a in axes]
    return measure


def _final_error(m, cs, w):
    return None if cs is None else cs['error'][-1]


def _stepped_axis(cs):
    move = cs['reference'][-1] - cs['measurement'][0]
    return int(np.argmax(np.abs(move)))


def _overshoot(m, cs, w):
    if cs is None:
        return None
    k = _stepped_axis(cs)
    return m['error']['overshoot_percent'][k] / 100.0


def _period(m, cs, w):
    if cs is None:
        return None
    from .metrics import damped_period
    k = _stepped_axis(cs)
    return damped_period(cs.t, cs['measurement'][:, k], cs['reference'][-1, k])


def error_dynamics(t, e0, kp, kd) -> np.ndarray:
    """e(t) (N, n) of e'' + K_D e' + K_P e = 0 per joint from e(0) = e0, e'(0) = 0 (the
    error of inverse dynamics control on the exact model after a step of the set-point
    from rest): the roots of s^2 + kd s + kp, any damping."""
    t = np.asarray(t, dtype=float)[:, None]
    e0, kp, kd = (np.broadcast_to(np.asarray(x, dtype=float), np.shape(e0)) for x in (e0, kp, kd))
    a = kd / 2.0
    disc = a * a - kp
    w = np.sqrt(np.abs(disc))
    small = w < 1e-9 * np.maximum(a, 1.0)
    ws = np.where(small, 1.0, w)
    under = (np.cos(ws * t) + a / ws * np.sin(ws * t))          # a^2 < kp
    over = (np.cosh(ws * t) + a / ws * np.sinh(ws * t))         # a^2 > kp
    critical = 1.0 + a * t
    shape = np.where(small, critical, np.where(disc < 0, under, over))
    return e0 * np.exp(-a * t) * shape


def _error_dynamics_step(p: Prediction, scenario, robot) -> None:
    """Settling time and overshoot of a set-point step under joint inverse dynamics
    (exact model, arm at rest): e'' + K_D e' + K_P e = 0 (Siciliano sec. 8.5.2), sampled
    at the simulator's rate and measured with the run's own metrics."""
    from .metrics import overshoot_percent, settling_time
    c, s = scenario.controller, scenario.simulator
    q0 = np.asarray(s.get('initial_positions') or robot.home, dtype=float)
    q_d = np.asarray(c['q_desired'], dtype=float)
    t = np.arange(0.0, scenario.duration, 1.0 / float(s.get('rate', 1000.0)))
    e = error_dynamics(t, q_d - q0, c['kp'], c['kd'])
    k = int(np.argmax(np.abs(q_d - q0)))
    p.rows.append(("error dynamics e'' + K_D e' + K_P e = 0: settling time (2 %) [s]",
                   settling_time(t, e), _settling, 0.05))
    overshoot = overshoot_percent(q_d - e)[k] / 100.0
    if overshoot > 1e-3:                     # underdamped: a number to compare
        p.rows.append(("error dynamics: overshoot of the joint that moves most (fraction)",
                       overshoot, _overshoot_joint(k), 0.05))


def _settling(m, cs, w):
    return None if cs is None else m['error']['settling_time_s']


def _overshoot_joint(k: int):
    def measure(m, cs, w):
        return None if cs is None else m['error']['overshoot_percent'][k] / 100.0
    return measure


def predict(scenario, robot) -> Prediction | None:
    """The prediction for the scenario's law, or None where theory gives none here."""
    law = scenario.law
    c = scenario.controller
    p = Prediction()
    mismatch = law in ('joint_inverse_dynamics', 'adaptive') and _mismatch(scenario)
    units = unit_list(joint_units(robot))
    if law == 'joint_inverse_dynamics' and mismatch:
        e = inverse_dynamics_steady_error(*_models(scenario), c['q_desired'], c['kp'])
        p.rows.append(('steady error on a wrong model e = K_P^-1 Bhat^-1 (g - ghat) at q_d - e '
                       f'{units}', e, _final_error, 0.05))
        return p
    if law in ('joint_pd_gravity', 'joint_inverse_dynamics', 'adaptive'):
        what = ' (adaptive, on a wrong model)' if law == 'adaptive' and mismatch else ''
        p.rows.append((f'steady joint position {units} = q_desired{what}', c['q_desired'],
                       _final_measurement, 1e-3))
        if law == 'joint_inverse_dynamics' and not c.get('trajectory_duration'):
            _error_dynamics_step(p, scenario, robot)
        return p
    if law == 'impedance' and not scenario.simulator.get('wall.enabled'):
        md, kd, kp = (float(np.asarray(c[k], dtype=float)[0]) for k in ('md', 'kd', 'kp'))
        overshoot, period = second_order_step(md, kd, kp)
        p.rows.append(('free-space step: overshoot exp(-zeta pi / sqrt(1 - zeta^2)) (axis x)',
                       overshoot, _overshoot, 0.05))
        p.rows.append(('free-space step: damped period 2 pi / (w_n sqrt(1 - zeta^2)) [s]',
                       period, _period, 0.05))
        return p
    if law in ('operational_pd_gravity', 'operational_inverse_dynamics'):
        from rrp3_description import UnreachableError
        x_d = np.asarray(c['x_desired'], dtype=float)
        axes = _position_axes(c)
        if axes != (0, 1, 2):            # a task on some axes (a planar arm's x, z)
            p.rows.append((f'steady end-effector position on {_axes_name(axes)} [m] = x_desired',
                           x_d[list(axes)], _final_position(axes, c), 1e-3))
            return p
        try:
            robot.ik(x_d)
        except UnreachableError:
            if robot.ik_method != 'closed_form':     # theory's top of the workspace: the RRP3's
                return None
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
                       _final_position(axes, c), 1e-3))
        return p
    if not scenario.simulator.get('wall.enabled'):
        return None
    x_r, n, k = _wall(scenario.simulator)
    if law in ('compliance', 'impedance', 'admittance'):
        axes = _position_axes(c)
        if axes != (0, 1, 2):
            # A task on some axes (a planar arm's x, z): the springs in series in that
            # plane; the wall's normal must lie in it (else no prediction).
            sel = list(axes)
            if abs(np.linalg.norm(n[sel]) - 1.0) > 1e-9 or (
                    law == 'compliance' and c['compliance_mode'] == 'active'):
                return None
            gains = np.asarray(c['kp'], dtype=float)
            gains = gains[sel] if len(gains) == 3 else np.broadcast_to(gains, (len(sel),))
            x_e, f_e = compliance_equilibrium(np.diag(gains), np.asarray(c['x_desired'])[sel],
                                              x_r[sel], n[sel], k)
            f3 = np.zeros(3)
            f3[sel] = f_e
            p.rows.append((f'equilibrium on {_axes_name(axes)} x_e = (K_P + K n n^T)^-1 '
                           '(K_P x_d + K n n^T x_r) [m]', x_e, _final_position(axes, c), 0.01))
            p.rows.append(('contact force K n n^T (x_r - x_e) [N]', f3, _steady_force, 0.01))
            return p
        kp = np.diag(np.asarray(c['kp'], dtype=float))
        if law == 'compliance' and c['compliance_mode'] == 'active':
            r_d = np.asarray(c['orientation_desired'], dtype=float).reshape(3, 3)
            kp = r_d @ kp @ r_d.T
        x_e, f_e = compliance_equilibrium(kp, c['x_desired'], x_r, n, k)
        p.rows.append(('equilibrium x_e = (K_P + K)^-1 (K_P x_d + K x_r) [m]', x_e,
                       _final_measurement, 0.01))
        p.rows.append(('contact force K (x_r - x_e) [N]', f_e, _steady_force, 0.01))
        return p
    if _position_axes(c) != (0, 1, 2):
        return None                  # the force laws' rows are written for a 3-D task
    f_d = np.asarray(c['f_desired'], dtype=float)
    if law == 'force_inner_position' and not np.any(np.asarray(c['ki'], dtype=float) > 0):
        kf = float(np.asarray(c['kf'], dtype=float) @ np.abs(n))
        err = (float(f_d @ n) - k * float((x_r - np.asarray(c['x_desired'])) @ n)) / (1.0 + kf * k)
        p.rows.append(('steady force with C_F = K_F: f_d - err n, err = (f_d.n - K (x_r - x_d).n) '
                       '/ (1 + K_F K) [N]', f_d - err * n, _steady_force, 0.01))
        p.rows.append(('steady force error along n, err = (f_d.n - K (x_r - x_d).n) / (1 + K_F K) '
                       '[N]', err, lambda m, cs, w: _along(_steady_force(m, cs, w), f_d, n), 0.01))
        return p
    if law == 'hybrid_force_motion':
        from rrp3_controllers.laws.interaction import unit_normal
        normal = unit_normal(np.asarray(c['constraint_normal'], dtype=float), f_d)
        p.rows.append(('steady force along the constraint normal = f_desired.n n [N]',
                       float(f_d @ normal) * normal, _steady_force, 0.01))
        plane = np.eye(3) - np.outer(n, n)
        x = plane @ np.asarray(c['x_desired'], dtype=float) + n * (float(x_r @ n)
                                                                   - float(f_d @ n) / k)
        p.rows.append(('steady position: x_d in the plane, x_r.n - f_d.n / K along n [m]', x,
                       _final_measurement, 0.01))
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
