"""Metrics on signals whose answers are known in closed form."""
import numpy as np
import pytest

from rrp3_sim.analysis import metrics


def test_settling_time_of_an_exponential():
    t = np.linspace(0.0, 5.0, 5001)
    e = np.exp(-2.0 * t)[:, None] * np.array([[1.0, 0.0, 0.0]])
    # ||e|| <= 2 % of its max from t = ln(50) / 2 on.
    assert metrics.settling_time(t, e) == pytest.approx(np.log(50.0) / 2.0, abs=2e-3)
    assert np.isnan(metrics.settling_time(t, np.ones((5001, 3))))


def test_overshoot_of_a_damped_step():
    t = np.linspace(0.0, 20.0, 20001)
    zeta, wn = 0.5, 2.0
    wd = wn * np.sqrt(1 - zeta**2)
    x = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    X = np.stack([x, -2.0 * x, np.zeros_like(x)], axis=1)
    expected = 100.0 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    np.testing.assert_allclose(metrics.overshoot_percent(X), [expected, expected, 0.0], rtol=1e-3)


def test_rms_final_steady_peak():
    e = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, 1.0]])
    assert metrics.final_error(e) == 1.0
    assert metrics.rms_error(e) == pytest.approx(np.sqrt((25.0 + 1.0) / 2.0))
    x = np.arange(100.0)[:, None] * np.ones((1, 3))
    np.testing.assert_allclose(metrics.steady(x), [94.5] * 3)
    np.testing.assert_allclose(metrics.peak_abs(-x), [99.0] * 3)


def test_damped_period_of_a_damped_oscillation():
    from rrp3_sim.analysis.metrics import damped_period
    t = np.arange(0.0, 3.0, 1e-3)
    wd, zeta_wn = 2.0 * np.pi / 0.4, 3.0
    x = 1.0 - np.exp(-zeta_wn * t) * np.cos(wd * t)
    assert damped_period(t, x, 1.0) == pytest.approx(0.4, rel=1e-3)
    assert np.isnan(damped_period(t, 1.0 - np.exp(-t), 1.0))       # no oscillation


def test_theory_rows_of_the_beyond_the_report_scenarios():
    """Each new shipped scenario has theory rows, computed from its parameters."""
    from rrp3_description import load_robot
    from rrp3_sim.analysis.theory import inverse_dynamics_steady_error, predict
    from rrp3_sim.scenario import load_scenario, shipped_scenarios
    robot = load_robot()
    scenarios = {s.name: s for s in map(load_scenario, shipped_scenarios())}
    for name in ('impedance', 'admittance', 'hybrid_force_motion',
                 'joint_inverse_dynamics_payload', 'adaptive_payload'):
        assert predict(scenarios[name], robot).rows, name
    jid = scenarios['joint_inverse_dynamics_payload']
    (quantity, e, _, tol), = predict(jid, robot).rows
    assert 'wrong model' in quantity and tol == 0.05
    heavy = robot.with_payload(jid.simulator['payload_mass'])
    np.testing.assert_allclose(e, inverse_dynamics_steady_error(robot, heavy,
                                                                jid.controller['q_desired'],
                                                                jid.controller['kp']))
    # At the fixed point: B^(q) K_P e = g(q) - g^(q) at q = q_d - e.
    q = np.asarray(jid.controller['q_desired']) - e
    np.testing.assert_allclose(robot.mass_matrix(q) @ (np.asarray(jid.controller['kp']) * e),
                               heavy.gravity(q) - robot.gravity(q), atol=1e-9)
    # The same law on the exact model predicts q_desired.
    exact = scenarios['joint_inverse_dynamics']
    assert 'q_desired' in predict(exact, robot).rows[0][0]
