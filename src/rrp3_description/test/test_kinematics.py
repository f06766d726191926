"""Forward kinematics against the report's eq. 3; Jacobians and their derivatives
against finite differences."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rrp3_description import RepresentationSingularityError


def eq3(q):
    """The report's eq. 3 typed in (ROBOT_CARD.md)."""
    q1, q2, q3 = q
    s1, c1, s3, c3 = math.sin(q1), math.cos(q1), math.sin(q3), math.cos(q3)
    return np.array([
        [-s1 * s3, -c1, c3 * s1, 0.4 * c1 + 0.3 * s1 + 0.24 * c3 * s1 + q2 * s1],
        [c1 * s3, -s1, -c1 * c3, 0.4 * s1 - 0.3 * c1 - 0.24 * c1 * c3 - q2 * c1],
        [c3, 0.0, s3, 0.24 * s3 + 0.15],
        [0.0, 0.0, 0.0, 1.0]])


def skew_to_vec(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_fk_equals_report_eq3(robot, sample_q):
    for _ in range(200):
        q = sample_q(robot)
        np.testing.assert_allclose(robot.fk(q), eq3(q), rtol=0, atol=1e-14)


def test_fk_at_reference_state(robot, ref):
    T = robot.fk(ref.q)
    np.testing.assert_allclose(T[:3, 3], [0.22, 0.4, 0.15 + 0.24 * math.sin(math.pi / 3)], atol=1e-15)
    np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-15)


def test_frames_chain(robot, sample_q):
    q = sample_q(robot)
    F = robot.frames(q)
    assert len(F) == 6
    np.testing.assert_array_equal(F[0], np.eye(4))
    np.testing.assert_allclose(F[1][:3, 3], [0, 0, 0.15], atol=1e-15)      # top of the base column
    np.testing.assert_allclose(F[-1], robot.fk(q), atol=0)
    np.testing.assert_allclose(F[4][:3, 3], F[-1][:3, 3], atol=1e-15)     # ee origin = frame 3 origin
    # joint 2 slides frame 2 along z1 by q2 + 0.3
    np.testing.assert_allclose(F[3][:3, 3] - F[2][:3, 3], (q[1] + 0.3) * F[2][:3, 2], atol=1e-15)
    # joint 1 turns about the vertical z0
    np.testing.assert_allclose(F[1][:3, 2], [0, 0, 1], atol=0)
    np.testing.assert_allclose(robot.ee_position(q), F[-1][:3, 3], atol=0)


def test_jacobian_equals_finite_differences(any_robot, sample_q):
    h = 1e-6
    robot = any_robot
    for _ in range(30):
        q = sample_q(robot)
        J = robot.jacobian(q)
        assert J.shape == (6, 3)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = h
            Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
            np.testing.assert_allclose(J[:3, k], (Tp[:3, 3] - Tm[:3, 3]) / (2 * h), atol=1e-9)
            dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
            np.testing.assert_allclose(J[3:, k], skew_to_vec(dR @ robot.fk(q)[:3, :3].T), atol=1e-9)


def test_zyz_inverts_the_euler_rotation(robot, rng):
    def Rz(a):
        return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])

    def Ry(a):
        return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])

    for _ in range(50):
        phi = np.array([rng.uniform(-3, 3), rng.uniform(0.05, 3.09), rng.uniform(-3, 3)])
        R = Rz(phi[0]) @ Ry(phi[1]) @ Rz(phi[2])          # Siciliano eq. 2.18
        np.testing.assert_allclose(robot.zyz(R), phi, atol=1e-12)


def test_analytical_jacobian_equals_finite_differences(robot, sample_q):
    h = 1e-6
    checked = 0
    while checked < 30:
        q = sample_q(robot)
        if abs(math.cos(q[2])) < 0.1:        # ZYZ singular at sin(theta) = |cos q3| = 0
            continue
        JA = robot.analytical_jacobian(q)
        for k in range(3):
            dq = np.zeros(3)
            dq[k] = h
            Tp, Tm = robot.fk(q + dq), robot.fk(q - dq)
            xp = np.r_[Tp[:3, 3], robot.zyz(Tp[:3, :3])]
            xm = np.r_[Tm[:3, 3], robot.zyz(Tm[:3, :3])]
            d = np.r_[xp[:3] - xm[:3], wrap(xp[3:] - xm[3:])] / (2 * h)
            np.testing.assert_allclose(JA[:, k], d, atol=1e-8)
        checked += 1


def test_analytical_jacobian_raises_at_the_representation_singularity(robot):
    with pytest.raises(RepresentationSingularityError, match="sin\\(theta\\)"):
        robot.analytical_jacobian([0.3, -0.1, math.pi / 2])


def test_jacobian_dot_equals_finite_differences_along_qd(any_robot, sample_q, rng):
    h = 1e-6
    robot = any_robot
    for _ in range(30):
        q = sample_q(robot)
        qd = rng.uniform(-2, 2, 3)
        fd = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(robot.jacobian_dot(q, qd), fd, atol=1e-8)


def test_analytical_jacobian_dot_equals_finite_differences(robot, sample_q, rng):
    h = 1e-6
    checked = 0
    while checked < 30:
        q = sample_q(robot)
        if abs(math.cos(q[2])) < 0.2:
            continue
        qd = rng.uniform(-2, 2, 3)
        fd = (robot.analytical_jacobian(q + h * qd) - robot.analytical_jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(robot.analytical_jacobian_dot(q, qd), fd, atol=1e-7)
        checked += 1


def test_ee_acceleration_is_J_qdd_plus_Jdot_qd(robot, sample_q, rng):
    """Second-order check of Jdot: p(t) along q(t) = q + qd t + qdd t^2/2."""
    h = 1e-4
    q, qd, qdd = sample_q(robot), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    p = lambda t: robot.ee_position(q + qd * t + 0.5 * qdd * t * t)
    acc_fd = (p(h) - 2 * p(0.0) + p(-h)) / h ** 2
    acc = robot.jacobian(q)[:3] @ qdd + robot.jacobian_dot(q, qd)[:3] @ qd
    np.testing.assert_allclose(acc, acc_fd, atol=1e-6)


def test_vectorised_kinematics_equal_per_state(any_robot, sample_q):
    robot = any_robot
    Q = sample_q(robot, 25)
    T = robot.fk(Q)
    J = robot.jacobian(Q)
    P = robot.ee_position(Q)
    F = robot.frames(Q)
    assert T.shape == (25, 4, 4) and J.shape == (25, 6, 3) and P.shape == (25, 3) and F[3].shape == (25, 4, 4)
    for i, q in enumerate(Q):
        np.testing.assert_allclose(T[i], robot.fk(q), atol=1e-15)
        np.testing.assert_allclose(J[i], robot.jacobian(q), atol=1e-15)
        np.testing.assert_allclose(P[i], robot.ee_position(q), atol=1e-15)
        for Fk, fk in zip(F, robot.frames(q)):
            np.testing.assert_allclose(Fk[i], fk, atol=1e-15)


def test_bad_shapes_are_rejected(robot):
    with pytest.raises(ValueError, match="shape"):
        robot.fk([0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        robot.jacobian(np.zeros((2, 2, 3)))
