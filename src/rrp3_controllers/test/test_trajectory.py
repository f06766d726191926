"""Reference generators: the quintic against its definition, and components()
(the float path the joint laws use) against the arrays of __call__."""
import numpy as np
import pytest

from rrp3_controllers.trajectory import Constant, Quintic, components, point_to_point

START = np.array([0.1, -0.2, 0.3])
GOAL = np.array([0.8, -0.05, 0.6])


def _quintic_by_definition(t, t0, T):
    tau = min(max((t - t0) / T, 0.0), 1.0)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T if 0.0 < tau < 1.0 else 0.0
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2 if 0.0 < tau < 1.0 else 0.0
    d = GOAL - START
    return START + s * d, sd * d, sdd * d


@pytest.mark.parametrize('t', [-1.0, 0.5, 0.5 + 1e-9, 0.9, 1.3, 2.0, 2.5, 2.5 + 1e-12, 7.0])
def test_quintic_matches_its_definition_and_components_match_call(t):
    ref = Quintic(START, GOAL, 0.5, 2.0)
    want = _quintic_by_definition(t, 0.5, 2.0)
    got = ref(t)
    comps = components(ref, t)
    for w, g, c in zip(want, got, comps):
        np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-12)
        assert isinstance(c, tuple) and all(isinstance(x, float) for x in c)
        np.testing.assert_allclose(c, g, rtol=1e-15, atol=1e-15)


def test_quintic_velocity_and_acceleration_are_the_derivatives():
    ref = Quintic(START, GOAL, 0.0, 1.5)
    h = 1e-6
    for t in (0.2, 0.75, 1.3):
        x_m, xd_m, _ = ref(t - h)
        x_p, xd_p, _ = ref(t + h)
        _, xd, xdd = ref(t)
        np.testing.assert_allclose((x_p - x_m) / (2 * h), xd, rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose((xd_p - xd_m) / (2 * h), xdd, rtol=1e-6, atol=1e-6)


def test_constant_is_read_only_and_has_zero_derivatives():
    ref = point_to_point(START, GOAL, 0.0, 0.0)
    assert isinstance(ref, Constant)
    x, xd, xdd = ref(3.0)
    np.testing.assert_array_equal(x, GOAL)
    assert not xd.any() and not xdd.any()
    with pytest.raises(ValueError):
        x[0] = 1.0        # shared between calls: must not be writable
    assert components(ref, 3.0) == (tuple(GOAL), (0.0,) * 3, (0.0,) * 3)


def test_components_of_a_plain_callable():
    ref = lambda t: (np.array([1.0, 2.0, t]), np.zeros(3), np.ones(3))  # noqa: E731
    assert components(ref, 0.25) == ((1.0, 2.0, 0.25), (0.0,) * 3, (1.0,) * 3)
