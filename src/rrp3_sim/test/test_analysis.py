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
