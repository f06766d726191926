"""The dynamics regressor Y(q, q', q'_r, q''_r) and the payload variant of a robot."""
from __future__ import annotations

import numpy as np
import pytest

from rrp3_description import RobotDescriptionError, inertial_parameters, regressor


def _states(rng, sample_q, robot, k=20):
    for _ in range(k):
        yield sample_q(robot), *(rng.uniform(-3.0, 3.0, robot.n) for _ in range(3))


@pytest.mark.parametrize("which", ["robot", "generic_robot_nomotors"])
def test_regressor_times_parameters_is_b_c_g(which, request, rng, sample_q):
    robot = request.getfixturevalue(which)
    pi = inertial_parameters(robot)
    assert pi.shape == (10 * robot.n,)
    for q, qd, qd_r, qdd_r in _states(rng, sample_q, robot):
        Y = regressor(robot, q, qd, qd_r, qdd_r)
        expected = (robot.mass_matrix(q) @ qdd_r + robot.coriolis_matrix(q, qd) @ qd_r
                    + robot.gravity(q))
        np.testing.assert_allclose(Y @ pi, expected, rtol=0, atol=1e-10)


def test_regressor_with_equal_velocities_is_inverse_dynamics(robot, rng, sample_q):
    pi = inertial_parameters(robot)
    for q, qd, _, qdd in _states(rng, sample_q, robot):
        np.testing.assert_allclose(regressor(robot, q, qd, qd, qdd) @ pi,
                                   robot.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-10)


def test_regressor_is_the_derivative_of_the_dynamics_in_the_parameters(robot, rng, sample_q,
                                                                       packaged_data, write_yaml):
    """A column of Y is the change of B q''_r + C q'_r + g per unit of its parameter:
    checked by rebuilding the robot with link 3's mass and first moment changed."""
    from rrp3_description import load_robot
    q, qd, qd_r, qdd_r = next(_states(rng, sample_q, robot, 1))
    Y = regressor(robot, q, qd, qd_r, qdd_r)
    data = packaged_data
    link = data["joints"][2]["link"]
    dm = 0.5
    m, c = link["mass"], np.array(link["com"])
    link["mass"] = m + dm
    link["com"] = (m * c / (m + dm)).tolist()      # same first moment m c
    # the inertia about the CoM changes so that the inertia about the origin stays
    ic = np.array([link["inertia"][k] for k in ("ixx", "iyy", "izz")])
    d_old, d_new = c, np.array(link["com"])
    for i, k in enumerate(("ixx", "iyy", "izz")):
        axis = np.eye(3)[i]
        arm = lambda d: float(d @ d - (d @ axis) ** 2)  # noqa: E731
        link["inertia"][k] = float(ic[i] + m * arm(d_old) - (m + dm) * arm(d_new))
    other = load_robot(write_yaml(data))
    dyn = lambda r: (r.mass_matrix(q) @ qdd_r + r.coriolis_matrix(q, qd) @ qd_r  # noqa: E731
                     + r.gravity(q))
    np.testing.assert_allclose(dyn(other) - dyn(robot), dm * Y[:, 20], atol=1e-10)


def test_motor_terms_are_refused(motor_robot):
    with pytest.raises(RobotDescriptionError, match="motor"):
        inertial_parameters(motor_robot)


def test_payload_is_a_point_mass_at_the_end_effector(robot, rng, sample_q):
    m_p = 1.5
    heavy = robot.with_payload(m_p)
    assert robot.with_payload(0.0) is robot
    assert heavy.params.joints[-1].link.mass == pytest.approx(robot.params.joints[-1].link.mass + m_p)
    for _ in range(5):
        q = sample_q(robot)
        J = robot.jacobian(q)[:3]
        # The point mass adds m_p J^T J to B and -m_p J^T g0 to g (eqs. 7.32, 7.39).
        np.testing.assert_allclose(heavy.mass_matrix(q), robot.mass_matrix(q) + m_p * J.T @ J,
                                   atol=1e-12)
        np.testing.assert_allclose(heavy.gravity(q),
                                   robot.gravity(q) - m_p * J.T @ robot.params.gravity, atol=1e-12)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), float("inf")])
def test_bad_payload_is_refused(robot, bad):
    with pytest.raises(RobotDescriptionError, match="payload_mass"):
        robot.with_payload(bad)


@pytest.mark.parametrize("which", ["robot", "generic_robot_nomotors", "payload"])
def test_the_regressor_kernel_is_the_numpy_regressor(which, request, rng, sample_q, robot):
    """Kernel 'regressor' (generated; C for the packaged robot, and for a payload,
    which changes no kinematics) against regressor() at random states, to 1e-12."""
    from rrp3_description import _ckernels
    arm = robot.with_payload(1.0) if which == "payload" else request.getfixturevalue(which)
    k = arm.kernel("regressor")
    assert (k is _ckernels.regressor) == (which != "generic_robot_nomotors")
    for q, qd, qd_r, qdd_r in _states(rng, sample_q, arm, 200):
        want = regressor(arm, q, qd, qd_r, qdd_r)
        got = np.array(k(q.tolist(), qd.tolist(), qd_r.tolist(), qdd_r.tolist()))
        assert got.shape == (arm.n * 10 * arm.n,)
        np.testing.assert_allclose(got.reshape(want.shape), want, rtol=0,
                                   atol=1e-12 * max(1.0, float(np.abs(want).max())))


def test_the_regressor_kernel_refuses_motor_terms(motor_robot):
    with pytest.raises(RobotDescriptionError, match="motor"):
        motor_robot.kernel("regressor")
