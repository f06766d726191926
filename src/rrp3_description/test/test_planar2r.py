"""The shipped planar 2R arm (config/planar2r.yaml) against the textbook and Pinocchio.

B(q), C(q, qd) and g(q) equal the closed form of Siciliano et al. for the
two-link planar arm with motors (sec. 7.3.2, eq. 7.82 and after), written out
here from the book's symbols; the rigid-body part (motors have no URDF form)
equals Pinocchio's crba/rnea on the URDF our generator writes for it. Random
states, 1e-9.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin

from rrp3_description import Robot, load_robot
from rrp3_description.params import MotorParams
from rrp3_description.urdf import generate_urdf

PATH = Path(__file__).resolve().parents[1] / "config" / "planar2r.yaml"
TOL = 1e-9
# The book's numbers (sec. 7.3.2 / 8.7), independent of the YAML.
A1 = A2 = 1.0
L1 = L2 = 0.5
ML1 = ML2 = 50.0
IL1 = IL2 = 10.0
KR1 = KR2 = 100.0
MM2 = 5.0
IM1 = IM2 = 0.01
G = 9.81


def _textbook(q, qd):
    """B, C, g of eq. 7.82 ff. (q1 from the horizontal, gravity along -y0)."""
    c1, c2, c12 = np.cos(q[0]), np.cos(q[1]), np.cos(q[0] + q[1])
    s2 = np.sin(q[1])
    b11 = (IL1 + ML1 * L1 ** 2 + KR1 ** 2 * IM1 + IL2 + ML2 * (A1 ** 2 + L2 ** 2 + 2 * A1 * L2 * c2)
           + IM2 + MM2 * A1 ** 2)
    b12 = IL2 + ML2 * (L2 ** 2 + A1 * L2 * c2) + KR2 * IM2
    b22 = IL2 + ML2 * L2 ** 2 + KR2 ** 2 * IM2
    h = -ML2 * A1 * L2 * s2
    C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
    g1 = (ML1 * L1 + MM2 * A1 + ML2 * A1) * G * c1 + ML2 * L2 * G * c12
    g2 = ML2 * L2 * G * c12
    return np.array([[b11, b12], [b12, b22]]), C, np.array([g1, g2])


def _states(robot, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(robot.lower, robot.upper), rng.normal(size=2) * 2.0, rng.normal(size=2) * 3.0


def test_it_loads_with_two_revolute_joints_and_a_home_inside_the_limits():
    robot = load_robot(PATH)
    assert robot.n == 2 and robot.joint_names == ("joint1", "joint2")
    np.testing.assert_allclose(robot.home, [-np.pi / 4, np.pi / 2])
    assert np.all(robot.lower <= robot.home) and np.all(robot.home <= robot.upper)
    # the arm moves in the base x-z plane, z up: stretched along x at q = 0, up at q1 = pi/2
    np.testing.assert_allclose(robot.ee_position([0.0, 0.0]), [2.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(robot.ee_position([np.pi / 2, 0.0]), [0.0, 0.0, 2.0], atol=1e-12)
    np.testing.assert_allclose(robot.ee_position([0.0, np.pi / 2]), [1.0, 0.0, 1.0], atol=1e-12)


def test_b_c_g_equal_the_textbooks_closed_form():
    robot = load_robot(PATH)
    for q, qd, qdd in _states(robot, 50, 3):
        B, C, g = _textbook(q, qd)
        np.testing.assert_allclose(robot.mass_matrix(q), B, rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.coriolis_matrix(q, qd), C, rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.gravity(q), g, rtol=0, atol=TOL)
        np.testing.assert_allclose(robot.inverse_dynamics(q, qd, qdd), B @ qdd + C @ qd + g,
                                   rtol=0, atol=TOL)


def test_gravity_hold_of_the_stretched_arm_is_inside_the_effort_limits():
    robot = load_robot(PATH)
    g = robot.gravity([0.0, 0.0])
    np.testing.assert_allclose(g, [1030.05, 245.25], atol=1e-9)
    assert np.all(np.abs(g) < robot.effort_limit)


def test_the_rigid_part_equals_pinocchios_on_our_urdf():
    """Motors have no URDF form: Pinocchio checks the model with them taken out."""
    params = load_robot(PATH).params
    rigid = Robot(dataclasses.replace(params, joints=tuple(dataclasses.replace(j, motor=MotorParams())
                                                           for j in params.joints)))
    model = pin.buildModelFromXML(generate_urdf(params))
    assert model.nv == 2
    data = model.createData()
    for q, qd, qdd in _states(rigid, 25, 5):
        np.testing.assert_allclose(rigid.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd),
                                   rtol=0, atol=TOL)
        M = pin.crba(model, data, q)
        np.testing.assert_allclose(rigid.mass_matrix(q), np.triu(M) + np.triu(M, 1).T, rtol=0, atol=TOL)
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(rigid.fk(q), data.oMf[model.getFrameId("ee_link")].homogeneous,
                                   rtol=0, atol=TOL)
