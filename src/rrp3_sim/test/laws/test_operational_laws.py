"""Operational-space motion laws (report 5.3, 5.4) and their shared helpers, in-process."""
import math

import numpy as np
import pytest

from rrp3_controllers.laws import LAWS, Measurement
from rrp3_controllers.laws.task import (LAMBDA_MAX, W_DLS, position_jacobian, robust_solve,
                                        task_kinematics, unreachable_reason)
from rrp3_controllers.trajectory import point_to_point

OPERATIONAL = ('operational_pd_gravity', 'operational_inverse_dynamics')
REACHABLE = ((0.45, -0.30, 0.20), (0.35, -0.45, 0.05), (0.50, -0.20, 0.30))


def make(name, defaults, robot, **over):
    p = defaults(name)
    p.update(over)
    return LAWS[name](robot, **p)


def test_task_kinematics_is_the_public_api_in_one_pass(robot):
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(robot.lower, robot.upper)
        qd = rng.uniform(-3.0, 3.0, 3)
        x, J, bias = task_kinematics(robot, q, qd)
        np.testing.assert_allclose(x, robot.ee_position(q), atol=1e-14)
        np.testing.assert_allclose(J, robot.jacobian(q)[:3], atol=1e-14)
        np.testing.assert_allclose(bias, robot.jacobian_dot(q, qd)[:3] @ qd, atol=1e-12)
        x2, J2 = position_jacobian(robot, q)
        np.testing.assert_array_equal(x2, x)
        np.testing.assert_array_equal(J2, J)
        # The position block of the analytical Jacobian is J_P (where J_A exists).
        if abs(math.cos(q[2])) > 1e-3:
            np.testing.assert_allclose(robot.analytical_jacobian(q)[:3], J, atol=1e-14)


def test_robust_solve_is_exact_away_from_singularities_and_bounded_at_them(robot):
    rng = np.random.default_rng(2)
    v = np.array([0.3, -1.0, 2.0])
    for _ in range(50):
        q = rng.uniform(robot.lower, robot.upper)
        J = robot.jacobian(q)[:3]
        x = robust_solve(J, v)
        if abs(np.linalg.det(J)) >= W_DLS:
            np.testing.assert_allclose(x, np.linalg.solve(J, v), rtol=1e-12, atol=1e-12)
        else:
            lam = LAMBDA_MAX * (1 - abs(np.linalg.det(J)) / W_DLS)
            assert np.linalg.norm(x) <= np.linalg.norm(v) / (2 * lam) * (1 + 1e-9)
            np.testing.assert_allclose(x, J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(3), v))
    # At the fold of link 3 (q3 = pi/2) J_P is singular: the damped inverse is finite.
    J = robot.jacobian(np.array([0.0, -0.1, math.pi / 2]))[:3]
    assert abs(np.linalg.det(J)) < 1e-12
    x = robust_solve(J, v)
    assert np.all(np.isfinite(x)) and np.linalg.norm(x) <= np.linalg.norm(v) / (2 * LAMBDA_MAX)
    # Continuous where the damping starts.
    J0 = np.diag([1.0, 1.0, W_DLS])
    np.testing.assert_allclose(robust_solve(J0 * (1 + 1e-9), v), robust_solve(J0 * (1 - 1e-9), v),
                               rtol=1e-6)


def test_unreachable_reason_names_why(robot):
    assert unreachable_reason(robot, (0.4, -0.39, 0.15)) is None
    why = unreachable_reason(robot, (0.4, -0.25, 0.5))
    assert 'height z = 0.5' in why
    why = unreachable_reason(robot, (0.4, -0.7, 0.15))
    assert 'prismatic' in why and 'stroke' in why
    law = LAWS['operational_pd_gravity'](robot, kp=[1, 1, 1], kd=[1, 1, 1])
    text = law.check_target([0.4, -0.25, 0.5])
    assert '[0.4, -0.25, 0.5]' in text and 'outside the workspace' in text and 'height' in text
    assert law.check_target([0.4, -0.39, 0.15]) is None


@pytest.mark.parametrize('name', OPERATIONAL)
@pytest.mark.parametrize('target', REACHABLE)
def test_reachable_targets_are_reached(name, target, robot, defaults, simulate):
    robot.ik(np.array(target))          # reachable (raises otherwise)
    law = make(name, defaults, robot)
    run = simulate(law, 3.0, target=target)
    np.testing.assert_allclose(run.x[-1], target, atol=1e-6)
    assert np.max(np.abs(run.error[-1])) < 1e-6
    np.testing.assert_allclose(run.x[-1], robot.ee_position(run.q[-1]), atol=1e-15)


def test_inverse_dynamics_tracks_a_task_space_quintic(robot, defaults, simulate):
    law = make('operational_inverse_dynamics', defaults, robot)
    x0 = robot.ee_position(np.array([0.0, -0.15, 0.0]))
    goal = np.array([0.5, -0.25, 0.28])
    law.set_reference(point_to_point(x0, goal, 0.0, 1.5))
    run = simulate(law, 2.0)
    # Exact model: only the zero-order hold separates the arm from the reference.
    assert np.max(np.abs(run.error)) < 1e-4, np.max(np.abs(run.error), axis=0)
    np.testing.assert_allclose(run.x[-1], goal, atol=1e-5)


def _z_range(robot):
    """The bottom and the top of the workspace: link 3 vertical (q3 = -+pi/2)."""
    return tuple(float(robot.ee_position(np.array([0.0, -0.1, s * math.pi / 2]))[2])
                 for s in (-1.0, 1.0))


@pytest.mark.parametrize('name', OPERATIONAL)
@pytest.mark.parametrize('target', [(0.4, -0.25, 0.5), (0.4, -0.25, -0.2), (0.4, -0.7, 0.15)])
def test_unreachable_targets_stay_bounded_with_a_steady_error(name, target, robot, defaults,
                                                              simulate):
    law = make(name, defaults, robot)
    assert law.check_target(target) is not None
    x0 = robot.ee_position(np.array([0.0, -0.15, 0.0]))
    law.set_reference(point_to_point(x0, target, 0.0, 1.0))
    run = simulate(law, 6.0)
    assert np.all(np.isfinite(run.effort)) and np.all(np.isfinite(run.q))
    assert np.all(np.abs(run.effort) <= robot.effort_limit + 1e-12)
    assert np.all(robot.lower - 1e-12 <= run.q) and np.all(run.q <= robot.upper + 1e-12)
    late = run.after(5.0)
    err = np.linalg.norm(late.error, axis=1)
    assert np.min(err) > 0.1          # the error does not go to zero
    assert np.ptp(err) < 5e-3         # and it settles (a small oscillation at most)
    z_bottom, z_top = _z_range(robot)
    if target[2] > z_top or target[2] < z_bottom:
        # Only the height is out of reach: the arm stops at the top (bottom) of the
        # workspace, right below (above) the target.
        d = target[2] - z_top if target[2] > z_top else target[2] - z_bottom
        assert np.max(np.abs(late.error[:, 2] - d)) < 3e-3, late.error[-1]
        assert np.max(np.abs(late.error[:, :2])) < 3e-3, late.error[-1]


def test_pd_gravity_effort_is_the_textbook_formula(robot):
    law = LAWS['operational_pd_gravity'](robot, kp=[100.0, 200.0, 300.0], kd=[1.0, 2.0, 3.0])
    q, qd = np.array([0.3, -0.1, 0.4]), np.array([0.2, -0.1, 0.3])
    x_d = np.array([0.45, -0.3, 0.2])
    law.set_reference(lambda t: (x_d, np.zeros(3), np.zeros(3)))
    out = law.compute(Measurement(0.0, q, qd))
    J = robot.analytical_jacobian(q)[:3]
    e = x_d - robot.ee_position(q)
    u = robot.gravity(q) + J.T @ (np.diag([100.0, 200.0, 300.0]) @ e) \
        - J.T @ np.diag([1.0, 2.0, 3.0]) @ J @ qd
    np.testing.assert_allclose(out.effort, u, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out.error, e)


def test_inverse_dynamics_effort_is_the_textbook_formula(robot):
    kp, kd = np.array([100.0, 150.0, 200.0]), np.array([20.0, 25.0, 30.0])
    law = LAWS['operational_inverse_dynamics'](robot, kp=kp, kd=kd)
    q, qd = np.array([0.3, -0.1, 0.4]), np.array([0.2, -0.1, 0.3])
    x_d, xd_d, xdd_d = np.array([0.45, -0.3, 0.2]), np.array([0.1, 0, 0]), np.array([0, 0.2, 0])
    law.set_reference(lambda t: (x_d, xd_d, xdd_d))
    out = law.compute(Measurement(0.0, q, qd))
    JA = robot.analytical_jacobian(q)[:3]
    JAd = robot.analytical_jacobian_dot(q, qd)[:3]
    e = x_d - robot.ee_position(q)
    y = np.linalg.solve(JA, xdd_d + kd * (xd_d - JA @ qd) + kp * e - JAd @ qd)
    u = robot.mass_matrix(q) @ y + robot.coriolis_matrix(q, qd) @ qd + robot.gravity(q)
    np.testing.assert_allclose(out.effort, u, rtol=1e-9, atol=1e-9)
