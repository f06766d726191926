"""damped_least_squares and the small SPD solver."""
from __future__ import annotations

import numpy as np
import pytest

from rrp3_description import damped_least_squares
from rrp3_description.linalg import solve_spd


def test_undamped_square_is_the_solution(rng):
    J = rng.normal(size=(3, 3))
    v = rng.normal(size=3)
    np.testing.assert_allclose(J @ damped_least_squares(J, v, 0.0), v, atol=1e-10)


def test_wide_and_tall_match_their_formulas(rng):
    for shape in ((3, 5), (6, 3)):
        J = rng.normal(size=shape)
        v = rng.normal(size=shape[0])
        lam = 0.3
        m, n = shape
        wide = J.T @ np.linalg.inv(J @ J.T + lam ** 2 * np.eye(m)) @ v
        tall = np.linalg.inv(J.T @ J + lam ** 2 * np.eye(n)) @ J.T @ v
        np.testing.assert_allclose(wide, tall, atol=1e-12)         # the same x either way
        np.testing.assert_allclose(damped_least_squares(J, v, lam), wide, atol=1e-12)


def test_undamped_wide_is_the_minimum_norm_solution(rng):
    J = rng.normal(size=(3, 6))
    v = rng.normal(size=3)
    np.testing.assert_allclose(damped_least_squares(J, v, 0.0), np.linalg.pinv(J) @ v, atol=1e-10)


def test_bounded_at_a_singularity(robot):
    J = robot.jacobian([0.0, -0.3, 0.0])[:3]        # an arm pose; make it rank deficient
    J[:, 2] = J[:, 0]
    x = damped_least_squares(J, np.array([1.0, 0.0, 0.0]), 0.05)
    assert np.all(np.isfinite(x)) and np.linalg.norm(x) < 1e3


def test_argument_checks():
    with pytest.raises(ValueError):
        damped_least_squares(np.eye(3), np.ones(2), 0.1)
    with pytest.raises(ValueError):
        damped_least_squares(np.eye(3), np.ones(3), -0.1)


def test_solve_spd(rng):
    A = rng.normal(size=(4, 4))
    A = A @ A.T + 4 * np.eye(4)
    b = rng.normal(size=4)
    np.testing.assert_allclose(solve_spd(A.tolist(), b.tolist()), np.linalg.solve(A, b), atol=1e-12)
    with pytest.raises(ValueError):
        solve_spd([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0])


def test_solve_spd_ldl_on_floats_and_arrays(rng):
    from rrp3_description.batch import VECTOR
    from rrp3_description.linalg import solve_spd_ldl
    for n in (1, 2, 3, 5):
        A = rng.normal(size=(n, n))
        A = A @ A.T + n * np.eye(n)
        b = rng.normal(size=n)
        np.testing.assert_allclose(solve_spd_ldl(A.tolist(), b.tolist()), np.linalg.solve(A, b), rtol=1e-12, atol=1e-13)
    N = 7                                            # N systems at once, components (N,) arrays
    As = rng.normal(size=(N, 3, 3))
    As = As @ As.transpose(0, 2, 1) + 3 * np.eye(3)
    bs = rng.normal(size=(N, 3))
    x = solve_spd_ldl([[As[:, i, j] for j in range(3)] for i in range(3)], [bs[:, i] for i in range(3)], VECTOR)
    np.testing.assert_allclose(np.array(x).T, np.linalg.solve(As, bs[..., None])[..., 0], rtol=1e-12, atol=1e-13)
    with pytest.raises(ValueError, match="not positive definite"):
        solve_spd_ldl([[1.0, 2.0], [2.0, 1.0]], [1.0, 1.0])
