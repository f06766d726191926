"""Dynamics: the report's numbers, agreement of the three inverse-dynamics methods,
structural properties, energy balance, forward dynamics, vectorised forms."""
from __future__ import annotations

import numpy as np
import pytest

METHODS = ("newton_euler", "lagrange", "lagrange_derivatives")


def vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


# ----------------------------------------------------------- report numbers
def test_report_energies(robot, ref):
    assert robot.kinetic_energy(ref.q, ref.qd) == pytest.approx(8.8520, abs=5e-5)
    assert robot.potential_energy(ref.q) == pytest.approx(10.8680, abs=5e-5)
    assert robot.total_energy(ref.q, ref.qd) == pytest.approx(8.8520 + 10.8680, abs=1e-4)


@pytest.mark.parametrize("method", METHODS)
def test_report_torques(robot, ref, method):
    tau = robot.inverse_dynamics(ref.q, ref.qd, ref.qdd, method=method)
    np.testing.assert_allclose(tau, [4.6117, -15.9957, 3.2947], rtol=0, atol=5e-5)


def test_card_intermediates(robot, ref):
    B = np.array([[1.05325, -1.6, 0.083138], [-1.6, 4.0, -0.207846], [0.083138, -0.207846, 0.1152]])
    np.testing.assert_allclose(robot.mass_matrix(ref.q), B, rtol=0, atol=1e-5)
    np.testing.assert_allclose(robot.coriolis_matrix(ref.q, ref.qd) @ ref.qd, [1.832443, -13.18, 1.762362],
                               rtol=0, atol=1e-5)
    np.testing.assert_allclose(robot.gravity(ref.q), [0.0, 0.0, 1.1772], rtol=0, atol=1e-5)


# ------------------------------------------------------------- agreement
@pytest.mark.parametrize("wrench", [None, 3, 6])
def test_three_methods_agree(any_robot, sample_q, rng, wrench):
    r = any_robot
    for _ in range(40):
        q, qd, qdd = sample_q(r), rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3)
        f = None if wrench is None else rng.uniform(-20, 20, wrench)
        taus = [r.inverse_dynamics(q, qd, qdd, method=m, f_ext=f) for m in METHODS]
        for t in taus[1:]:
            np.testing.assert_allclose(t, taus[0], rtol=0, atol=1e-10)


def test_methods_differ_with_and_without_motors(robot, motor_robot, ref):
    """The motor fixture must actually change the dynamics (else the agreement test proves little)."""
    a = robot.inverse_dynamics(ref.q, ref.qd, ref.qdd)
    b = motor_robot.inverse_dynamics(ref.q, ref.qd, ref.qdd)
    assert np.all(np.abs(a - b) > 1e-3)


def test_unknown_method(robot, ref):
    with pytest.raises(ValueError, match="unknown method"):
        robot.inverse_dynamics(ref.q, ref.qd, ref.qdd, method="euler")


# ------------------------------------------------------------ structure
def test_mass_matrix_symmetric_positive_definite(any_robot, sample_q):
    for _ in range(50):
        B = any_robot.mass_matrix(sample_q(any_robot))
        np.testing.assert_array_equal(B, B.T)
        assert np.linalg.eigvalsh(B)[0] > 0


def test_bdot_minus_2c_is_skew(any_robot, sample_q, rng):
    for _ in range(30):
        q, qd = sample_q(any_robot), rng.uniform(-3, 3, 3)
        dB = any_robot.mass_matrix_derivative(q)
        Bdot = np.tensordot(qd, dB, axes=1)
        N = Bdot - 2 * any_robot.coriolis_matrix(q, qd)
        np.testing.assert_allclose(N, -N.T, rtol=0, atol=1e-12)


def test_mass_matrix_derivative_equals_finite_differences(any_robot, sample_q):
    h = 1e-6
    for _ in range(20):
        q = sample_q(any_robot)
        dB = any_robot.mass_matrix_derivative(q)
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            fd = (any_robot.mass_matrix(q + e) - any_robot.mass_matrix(q - e)) / (2 * h)
            np.testing.assert_allclose(dB[k], fd, rtol=0, atol=1e-8)


def test_gravity_is_the_gradient_of_the_potential(any_robot, sample_q):
    h = 1e-6
    for _ in range(20):
        q = sample_q(any_robot)
        fd = [(any_robot.potential_energy(q + e) - any_robot.potential_energy(q - e)) / (2 * h)
              for e in np.eye(3) * h]
        np.testing.assert_allclose(any_robot.gravity(q), fd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(any_robot.inverse_dynamics(q, np.zeros(3), np.zeros(3)),
                                   any_robot.gravity(q), rtol=0, atol=1e-12)


def test_power_balance(any_robot, sample_q, rng):
    """d(K + U)/dt = qd^T (tau - friction(qd) + J^T f_ext) along the motion (q, qd, qdd)."""
    r = any_robot
    h = 1e-5
    for _ in range(10):
        q, qd, qdd = sample_q(r), rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        f = rng.uniform(-10, 10, 6)
        tau = r.inverse_dynamics(q, qd, qdd, f_ext=f)
        E = lambda t: r.total_energy(q + qd * t + 0.5 * qdd * t * t, qd + qdd * t)
        dE = (E(h) - E(-h)) / (2 * h)
        power = qd @ (tau - r.friction(qd) + r.jacobian(q).T @ f)
        assert dE == pytest.approx(power, abs=1e-6 * max(1.0, abs(power)))


def test_external_force_enters_by_virtual_work(any_robot, sample_q, rng):
    """tau(f) - tau(0) = -d(f . p_ee(q))/dq: the environment pushing ON the end-effector helps."""
    h = 1e-6
    robot = any_robot
    for _ in range(10):
        q, qd, qdd = sample_q(robot), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        f = rng.uniform(-10, 10, 3)
        d = robot.inverse_dynamics(q, qd, qdd, f_ext=f) - robot.inverse_dynamics(q, qd, qdd)
        grad = [(f @ robot.ee_position(q + e) - f @ robot.ee_position(q - e)) / (2 * h) for e in np.eye(3) * h]
        np.testing.assert_allclose(d, -np.array(grad), rtol=0, atol=1e-8)


@pytest.mark.parametrize("pair", [("robot", "motor_robot"), ("generic_robot_nomotors", "generic_robot")])
def test_rotor_kinetic_energy_matches_the_motor_model(request, pair, sample_q, rng):
    """K(with motors) - K(without) = sum 1/2 m_m |v_m|^2 + 1/2 I_m (z^T omega_{i-1} + k_r qd_i)^2,
    rotor i at the origin of frame i-1 (velocities from finite differences of the frames)."""
    robot, motor_robot = (request.getfixturevalue(name) for name in pair)
    h = 1e-6
    for _ in range(10):
        q, qd = sample_q(robot), rng.uniform(-2, 2, 3)
        Fp, Fm, F0 = robot.frames(q + h * qd), robot.frames(q - h * qd), robot.frames(q)
        k = 0.0
        for i, joint in enumerate(motor_robot.params.joints):
            mo = joint.motor
            Tp, Tm, T0 = Fp[i + 1], Fm[i + 1], F0[i + 1]       # frames[i + 1] is DH frame i
            v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            w = vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T)
            spin = T0[:3, 2] @ w + mo.gear_ratio * qd[i]
            k += 0.5 * mo.rotor_mass * v @ v + 0.5 * mo.rotor_inertia * spin ** 2
        dk = motor_robot.kinetic_energy(q, qd) - robot.kinetic_energy(q, qd)
        assert dk == pytest.approx(k, rel=1e-7)


def test_friction(motor_robot, rng):
    qd = rng.uniform(-2, 2, 3)
    fv = np.array([j.friction.viscous for j in motor_robot.params.joints])
    fs = np.array([j.friction.coulomb for j in motor_robot.params.joints])
    np.testing.assert_allclose(motor_robot.friction(qd), fv * qd + fs * np.sign(qd), atol=0)
    assert np.all(motor_robot.friction(np.zeros(3)) == 0)


# ------------------------------------------------------- forward dynamics
@pytest.mark.parametrize("wrench", [None, 3, 6])
def test_forward_dynamics_inverts_inverse_dynamics(any_robot, sample_q, rng, wrench):
    r = any_robot
    for _ in range(30):
        q, qd, qdd = sample_q(r), rng.uniform(-3, 3, 3), rng.uniform(-5, 5, 3)
        f = None if wrench is None else rng.uniform(-20, 20, wrench)
        tau = r.inverse_dynamics(q, qd, qdd, f_ext=f)
        np.testing.assert_allclose(r.forward_dynamics(q, qd, tau, f_ext=f), qdd, rtol=0, atol=1e-9)
        B, C, g = r.mass_matrix(q), r.coriolis_matrix(q, qd), r.gravity(q)
        J = r.jacobian(q)
        Jt_f = 0.0 if f is None else (J[:3] if len(f) == 3 else J).T @ f
        expected = np.linalg.solve(B, tau - C @ qd - g - r.friction(qd) + Jt_f)
        np.testing.assert_allclose(r.forward_dynamics(q, qd, tau, f_ext=f), expected, rtol=0, atol=1e-9)


# ----------------------------------------------------------- vectorised
def test_vectorised_dynamics_equal_per_state(any_robot, sample_q, rng):
    r = any_robot
    N = 20
    Q, QD, QDD = sample_q(r, N), rng.uniform(-3, 3, (N, 3)), rng.uniform(-5, 5, (N, 3))
    F6 = rng.uniform(-20, 20, (N, 6))
    TAU = rng.uniform(-10, 10, (N, 3))
    B, g = r.mass_matrix(Q), r.gravity(Q)
    K, U, E = r.kinetic_energy(Q, QD), r.potential_energy(Q), r.total_energy(Q, QD)
    C, dB = r.coriolis_matrix(Q, QD), r.mass_matrix_derivative(Q)
    ids = {m: r.inverse_dynamics(Q, QD, QDD, method=m) for m in METHODS}
    ids_f = {m: r.inverse_dynamics(Q, QD, QDD, method=m, f_ext=F6) for m in METHODS}
    id_f3 = r.inverse_dynamics(Q, QD, QDD, f_ext=[1.0, -2.0, 3.0])      # one force for all states
    fd, fd_f = r.forward_dynamics(Q, QD, TAU), r.forward_dynamics(Q, QD, TAU, f_ext=F6)
    assert B.shape == (N, 3, 3) and g.shape == (N, 3) and K.shape == (N,) and U.shape == (N,)
    assert ids["newton_euler"].shape == (N, 3) and fd.shape == (N, 3)
    for i in range(N):
        q, qd, qdd = Q[i], QD[i], QDD[i]
        np.testing.assert_allclose(B[i], r.mass_matrix(q), atol=1e-14)
        np.testing.assert_allclose(g[i], r.gravity(q), atol=1e-14)
        np.testing.assert_allclose(C[i], r.coriolis_matrix(q, qd), atol=1e-13)
        np.testing.assert_allclose(dB[i], r.mass_matrix_derivative(q), atol=1e-13)
        assert K[i] == pytest.approx(r.kinetic_energy(q, qd), abs=1e-13)
        assert U[i] == pytest.approx(r.potential_energy(q), abs=1e-13)
        assert E[i] == pytest.approx(r.total_energy(q, qd), abs=1e-13)
        for m in METHODS:
            np.testing.assert_allclose(ids[m][i], r.inverse_dynamics(q, qd, qdd, method=m), atol=1e-12)
            np.testing.assert_allclose(ids_f[m][i], r.inverse_dynamics(q, qd, qdd, method=m, f_ext=F6[i]),
                                       atol=1e-12)
        np.testing.assert_allclose(id_f3[i], r.inverse_dynamics(q, qd, qdd, f_ext=[1.0, -2.0, 3.0]), atol=1e-12)
        np.testing.assert_allclose(fd[i], r.forward_dynamics(q, qd, TAU[i]), atol=1e-11)
        np.testing.assert_allclose(fd_f[i], r.forward_dynamics(q, qd, TAU[i], f_ext=F6[i]), atol=1e-11)


def test_shape_errors(robot, ref):
    with pytest.raises(ValueError, match="same shape"):
        robot.inverse_dynamics(ref.q, np.zeros((2, 3)), ref.qdd)
    with pytest.raises(ValueError, match="f_ext"):
        robot.inverse_dynamics(ref.q, ref.qd, ref.qdd, f_ext=[1.0, 2.0])
    with pytest.raises(ValueError, match="f_ext"):
        robot.forward_dynamics(ref.q, ref.qd, ref.qdd, f_ext=np.zeros((4, 3)))


def test_external_moment_enters_by_virtual_work(any_robot, sample_q, rng):
    """A pure moment M on the end-effector: tau(M) - tau(0) = -J_O^T M, with J_O from
    finite differences of the orientation (independent of the Jacobian code)."""
    h = 1e-6
    r = any_robot
    for _ in range(10):
        q, qd, qdd = sample_q(r), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        M = rng.uniform(-5, 5, 3)
        d = r.inverse_dynamics(q, qd, qdd, f_ext=np.r_[0.0, 0.0, 0.0, M]) - r.inverse_dynamics(q, qd, qdd)
        R0 = r.fk(q)[:3, :3]
        JO = np.column_stack([vee((r.fk(q + e)[:3, :3] - r.fk(q - e)[:3, :3]) / (2 * h) @ R0.T)
                              for e in np.eye(3) * h])
        np.testing.assert_allclose(d, -JO.T @ M, rtol=0, atol=1e-8)


def test_chunked_vectorised_calls_equal_unchunked(any_robot, sample_q, rng, monkeypatch):
    """Large batches run in blocks of robot.CHUNK states; the result must not depend on it."""
    import rrp3_description.robot as robot_module
    r = any_robot
    N = 23
    Q, QD, QDD = sample_q(r, N), rng.uniform(-3, 3, (N, 3)), rng.uniform(-5, 5, (N, 3))
    F = rng.uniform(-5, 5, (N, 6))
    calls = {
        "id": lambda: r.inverse_dynamics(Q, QD, QDD, f_ext=F),
        "id_lagrange": lambda: r.inverse_dynamics(Q, QD, QDD, "lagrange", F),
        "fd": lambda: r.forward_dynamics(Q, QD, QDD, f_ext=F),
        "B": lambda: r.mass_matrix(Q), "K": lambda: r.kinetic_energy(Q, QD), "E": lambda: r.total_energy(Q, QD),
        "fk": lambda: r.fk(Q), "J": lambda: r.jacobian(Q), "C": lambda: r.coriolis_matrix(Q, QD),
    }
    whole = {k: f() for k, f in calls.items()}
    monkeypatch.setattr(robot_module, "CHUNK", 5)
    for k, f in calls.items():
        np.testing.assert_allclose(f(), whole[k], rtol=0, atol=1e-13, err_msg=k)
