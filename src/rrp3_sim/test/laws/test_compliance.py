"""Compliance control (report 5.5), passive and active, in contact with the elastic wall."""
import math

import numpy as np
import pytest

from rrp3_controllers.laws import LAWS, Measurement
from rrp3_controllers.laws.compliance import desired_frame_jacobian

STIFFNESSES = (500.0, 1000.0, 2000.0, 5000.0)
#: 2 cm behind the default wall (its plane is y = -0.45, normal +y), reachable.
X_BEHIND = np.array([0.42, -0.47, 0.17])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def equilibrium(K_law, K, n, x_d, x_r):
    """Springs in series (Siciliano eq. 9.3, 3-D): K_law (x_d - x) + K n n^T (x_r - x) = 0."""
    Kw = K * np.outer(n, n)
    x = np.linalg.solve(K_law + Kw, K_law @ x_d + Kw @ x_r)
    return x, Kw @ (x_r - x)


def make(defaults, robot, **over):
    p = defaults('compliance')
    p.update(over)
    return LAWS['compliance'](robot, **p)


@pytest.mark.parametrize('K', STIFFNESSES)
def test_passive_equilibrium_is_the_series_springs(K, robot, defaults, simulate, wall):
    law = make(defaults, robot)
    run = simulate(law, 2.5, wall=wall.of(K), target=X_BEHIND)
    x_e, f_e = equilibrium(np.diag(law.kp), K, wall.normal, X_BEHIND, wall.point)
    # Along the normal: x_e = (K_P + K)^-1 (K_P x_d + K x_r).
    kp_n = law.kp[1]
    assert x_e[1] == pytest.approx((kp_n * X_BEHIND[1] + K * wall.point[1]) / (kp_n + K))
    np.testing.assert_allclose(run.x[-1], x_e, atol=1e-7)
    np.testing.assert_allclose(run.force[-1], f_e, rtol=1e-4, atol=1e-6)
    # The error is left along the normal only.
    assert abs(run.error[-1][1] - (X_BEHIND[1] - x_e[1])) < 1e-7
    assert np.max(np.abs(run.error[-1][[0, 2]])) < 1e-7


@pytest.mark.parametrize('K', (500.0, 5000.0))
def test_active_compliance_uses_the_stiffness_of_the_desired_frame(K, robot, simulate, wall):
    # R_d turns the desired x axis onto the wall normal (base y): along the normal
    # the law is as stiff as kp[0], not kp[1] as the passive law would be.
    kp = np.array([1500.0, 600.0, 1000.0])
    R_d = rot_z(math.pi / 2)
    law = LAWS['compliance'](robot, kp=kp, kd=[100.0] * 3, compliance_mode='active',
                             orientation_desired=R_d.reshape(-1))
    np.testing.assert_allclose(law.stiffness(), R_d @ np.diag(kp) @ R_d.T)
    run = simulate(law, 2.5, wall=wall.of(K), target=X_BEHIND)
    x_e, f_e = equilibrium(R_d @ np.diag(kp) @ R_d.T, K, wall.normal, X_BEHIND, wall.point)
    x_passive, _ = equilibrium(np.diag(kp), K, wall.normal, X_BEHIND, wall.point)
    assert abs(x_e[1] - x_passive[1]) > 1e-3       # the test tells active from passive
    np.testing.assert_allclose(run.x[-1], x_e, atol=1e-7)
    np.testing.assert_allclose(run.force[-1], f_e, rtol=1e-4)
    # The report's observation: the error stays where the wall acts, ~0 elsewhere.
    assert abs(run.error[-1][1]) > 1e-3
    assert np.max(np.abs(run.error[-1][[0, 2]])) < 1e-7


def test_active_compliance_with_a_general_orientation_couples_the_axes(robot, simulate, wall):
    # A rotation that mixes the normal with the plane: the base-frame stiffness
    # R_d K_P R_d^T is not diagonal, and the equilibrium follows it.
    kp = np.array([1500.0, 600.0, 1000.0])
    R_d = rot_z(0.4) @ rot_y(0.3)
    law = LAWS['compliance'](robot, kp=kp, kd=[100.0] * 3, compliance_mode='active',
                             orientation_desired=R_d.reshape(-1))
    run = simulate(law, 3.0, wall=wall.of(2000.0), target=X_BEHIND)
    x_e, f_e = equilibrium(R_d @ np.diag(kp) @ R_d.T, 2000.0, wall.normal, X_BEHIND, wall.point)
    np.testing.assert_allclose(run.x[-1], x_e, atol=1e-7)
    np.testing.assert_allclose(run.force[-1], f_e, rtol=1e-4)


def test_active_with_identity_is_passive(robot):
    kw = dict(kp=[900.0, 800.0, 700.0], kd=[90.0, 80.0, 70.0])
    a = LAWS['compliance'](robot, compliance_mode='active', **kw)
    p = LAWS['compliance'](robot, compliance_mode='passive', **kw)
    for law in (a, p):
        law.set_reference(lambda t: (X_BEHIND, np.zeros(3), np.zeros(3)))
    m = Measurement(0.0, np.array([0.2, -0.1, 0.3]), np.array([0.1, 0.2, -0.3]))
    np.testing.assert_allclose(a.compute(m).effort, p.compute(m).effort, rtol=1e-14, atol=1e-14)


def test_desired_frame_jacobian_is_the_reports_and_differentiates_the_error(robot):
    """x~ = -[R_d^T (o_e - o_d); zyz(R_d^T R_e)] has x~' = -J_Ad q' (report eq. 33)."""
    R_d = rot_z(0.4) @ rot_y(0.3)
    o_d = np.array([0.4, -0.4, 0.2])
    q = np.array([0.3, -0.12, 0.5])
    qd = np.array([0.4, -0.2, 0.7])
    J_ad = desired_frame_jacobian(robot, q, o_d, R_d)
    np.testing.assert_allclose(J_ad[:3], R_d.T @ robot.jacobian(q)[:3], atol=1e-15)

    def x_tilde(q):
        T = robot.fk(q)
        return -np.concatenate([R_d.T @ (T[:3, 3] - o_d), robot.zyz(R_d.T @ T[:3, :3])])
    h = 1e-6
    rate = (x_tilde(q + h * qd) - x_tilde(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(rate, -J_ad @ qd, atol=1e-7)
    # The law's position block is the one it uses.
    law = LAWS['compliance'](robot, kp=[1.0] * 3, kd=[0.0] * 3, compliance_mode='active',
                             orientation_desired=R_d.reshape(-1))
    np.testing.assert_allclose(law.R_dT @ robot.jacobian(q)[:3], J_ad[:3])
