"""Task-space laws on arms other than the report's (Siciliano secs. 3.5, 3.7, 8.6):
a 7-joint Panda (redundant: null-space posture, 6-D task) and a planar 2R arm
(task_axes xz), in closed loop with rrp3_sim.plant.Plant; the refusals.

Each law gets the node's default gains of that law (the installed schema),
so these runs are what the controller does by default on those arms.
"""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from rrp3_description import load_robot
from rrp3_controllers.laws import LAWS, TASK, Measurement
from rrp3_controllers.trajectory import point_to_point
from rrp3_controllers.laws.task import (damped_pinv, damping, dynamically_consistent_inverse,
                                        orientation_error, quaternion, robust_solve,
                                        rotation_vector)
from rrp3_ros.validation import ParameterValueError
from rrp3_sim.wall import Wall

PANDA = 'package://rrp3_description/urdf/panda.urdf'
#: Franka's "ready" pose: every joint well inside its limits.
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
TASK_LAWS = sorted(name for name, law in LAWS.items() if law.space == TASK)


@pytest.fixture(scope='module')
def panda():
    return load_robot(PANDA)


def planar_yaml(tmp_path) -> str:
    """A planar 2R arm (links 0.4 m and 0.3 m, 1 kg each) moving in the base x-z
    plane: the report arm's YAML with its joints replaced (DH, Siciliano sec. 2.9.1)."""
    doc = yaml.safe_load(open(load_robot().params.source))
    doc.pop('home'), doc.pop('hold_damping')      # the packaged arm's: 3 values each
    doc['name'] = 'planar2r_test'
    doc['base_dh'] = {'a': 0.0, 'alpha': 'pi/2', 'd': 0.0, 'theta': 0.0}   # z0 horizontal
    doc['ee_dh'] = {'a': 0.0, 'alpha': 0.0, 'd': 0.0, 'theta': 0.0}
    joints = []
    for i, a in enumerate((0.4, 0.3)):
        j = copy.deepcopy(doc['joints'][0])
        j['name'], j['link']['name'] = f'joint{i + 1}', f'link{i + 1}'
        j['dh'] = {'a': a, 'alpha': 0.0, 'd': 0.0, 'theta': 0.0}
        j['limits'] = {'lower': '-pi', 'upper': 'pi', 'velocity': 10.0, 'effort': 60.0}
        j['link'].update(mass=1.0, com=[-a / 2, 0.0, 0.0],
                         inertia={'ixx': 1e-4, 'iyy': a * a / 12, 'izz': a * a / 12,
                                  'ixy': 0.0, 'ixz': 0.0, 'iyz': 0.0})
        joints.append(j)
    doc['joints'] = joints
    path = tmp_path / 'planar2r.yaml'
    path.write_text(yaml.safe_dump(doc))
    return str(path)


@pytest.fixture(scope='module')
def planar(tmp_path_factory):
    return load_robot(planar_yaml(tmp_path_factory.mktemp('planar')))


def law_on(robot, name, defaults, **given):
    return LAWS[name](robot, **{**defaults(name), **given})


def margin(robot, q) -> float:
    """The smallest distance of any joint of any row of q to its limits [rad | m]."""
    q = np.atleast_2d(q)
    return float(np.min(np.minimum(q - robot.lower, robot.upper - q)))


def rz(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_the_report_arm_keeps_the_float_path(robot, defaults):
    """n = 3, task_axes xyz: every task law takes the unrolled float code of the
    report (its bit-identical bags: test_fast.py); a 3-joint 3-D task has no null space."""
    for name in TASK_LAWS:
        law = law_on(robot, name, defaults)
        assert law._square and law.k == 3 and law.axes == (0, 1, 2), name
        assert LAWS[name].unsupported(robot) is None


def test_the_damping_is_the_report_s_on_the_square_arm(robot):
    """w = sqrt(det(J J^T)) = |det J| for a square J: the report's variable damping."""
    for q in ([0.3, -0.1, 0.4], [0.0, -0.29, math.pi / 2 - 0.01]):
        J = robot.jacobian(np.array(q))[:3]
        w = abs(np.linalg.det(J))
        assert math.sqrt(np.linalg.det(J @ J.T)) == pytest.approx(w, rel=1e-12)
        expected = 0.0 if w >= 0.03 else (0.1 * (1 - w / 0.03)) ** 2
        assert damping(J) == pytest.approx(expected, abs=1e-15)
    J = robot.jacobian(np.array([0.0, -0.29, math.pi / 2]))[:3]       # the fold of link 3
    assert damping(J) > 0.0
    rng = np.random.default_rng(5)               # the general inverse is the report's
    for q in [[0.0, -0.29, math.pi / 2], [0.0, -0.29, math.pi / 2 - 0.2],
              *rng.uniform(robot.lower, robot.upper, (20, 3))]:
        J, v = robot.jacobian(np.array(q))[:3], rng.normal(size=3)
        np.testing.assert_allclose(damped_pinv(J) @ v, robust_solve(J, v), rtol=1e-9, atol=1e-12)
    assert np.all(np.isfinite(damped_pinv(J))) and np.abs(damped_pinv(J)).max() < 1e3


@pytest.mark.parametrize('name', ['operational_pd_gravity', 'operational_inverse_dynamics'])
def test_panda_reaches_a_3d_point_inside_the_limits(panda, defaults, simulate, name):
    x_d = panda.ee_position(READY) + [0.1, 0.15, -0.1]
    law = law_on(panda, name, defaults, x_desired=x_d, q_rest=READY)
    assert law.k == 3 and not law._square
    run = simulate(law, 3.0, q0=READY, plant_robot=panda)
    assert np.abs(run.error[-1]).max() < 1e-3
    np.testing.assert_allclose(panda.ee_position(run.q[-1]), x_d, atol=1e-3)
    assert margin(panda, run.q) > 0.05              # no joint at (or near) a stop
    assert run.error.shape[1] == 3


@pytest.mark.parametrize('name', ['operational_pd_gravity', 'operational_inverse_dynamics'])
def test_panda_6d_task_reaches_position_and_orientation(panda, defaults, simulate, name):
    x_d = panda.ee_position(READY) + [0.1, 0.15, -0.1]
    R_d = rz(0.3) @ panda.fk(READY)[:3, :3]          # a 180 degree rotation from the base
    law = law_on(panda, name, defaults, x_desired=x_d, q_rest=READY,
                 orientation_desired=R_d.reshape(-1).tolist())
    assert law.k == 6
    run = simulate(law, 4.0, q0=READY, plant_robot=panda)
    T = panda.fk(run.q[-1])
    np.testing.assert_allclose(T[:3, 3], x_d, atol=1e-3)
    assert np.linalg.norm(rotation_vector(R_d @ T[:3, :3].T)) < 1e-3
    assert margin(panda, run.q) > 0.05
    # ~/state: position, then the rotation vectors of R_d, R_e and R_d R_e^T
    assert run.error.shape[1] == 6
    np.testing.assert_allclose(run.error[0, 3:], [0.0, 0.0, 0.3], atol=1e-9)
    np.testing.assert_allclose(run.x[-1, 3:], rotation_vector(T[:3, :3]), atol=1e-12)


@pytest.mark.parametrize('name, force', [
    ('force_inner_position', 10.0), ('force_inner_velocity', 10.0),
    ('parallel_force_position', 10.0), ('hybrid_force_motion', 10.0),
    # springs in series, K_P (x_d - x_r) K / (K_P + K) along n: 400 * 0.05 * 2000 / 2400
    ('impedance', 50.0 / 3), ('admittance', 50.0 / 3),
    ('compliance', 1000 * 0.05 * 2000 / 3000)])
def test_panda_interaction_laws_against_a_wall(panda, defaults, simulate, name, force):
    """The force and interaction laws on the redundant Panda (J#, posture): a wall
    5 cm in front of the end-effector (normal -x, 2000 N/m), x_desired 10 cm in:
    the textbook's force at rest, x_d held in the wall's plane, no joint stop.
    (A step of x_desired saturates the Panda's 12 N m wrists with admittance's
    stiff inner loop; every law gets a 1 s quintic, as trajectory_duration gives.)"""
    x0 = panda.ee_position(READY)
    x_d = x0 + [0.1, 0.05, -0.05]
    wall = Wall((float(x0[0]) + 0.05, 0.0, 0.0), (-1.0, 0.0, 0.0), 2000.0, 20.0)
    given = {'f_desired': [-10.0, 0.0, 0.0]} if 'f_desired' in LAWS[name].parameters else {}
    law = law_on(panda, name, defaults, x_desired=x_d, q_rest=READY, **given)
    law.set_reference(point_to_point(x0, x_d, 0.0, 1.0))
    run = simulate(law, 4.0, wall=wall, q0=READY, plant_robot=panda)
    np.testing.assert_allclose(run.force[-1], [-force, 0.0, 0.0], atol=0.02)
    np.testing.assert_allclose(panda.ee_position(run.q[-1])[1:], x_d[1:], atol=1e-3)
    assert margin(panda, run.q) > 0.05


def test_panda_unreachable_target_is_warned_and_pd_gravity_settles(panda, defaults, simulate):
    """A target 1.2 m out (the Panda reaches ~0.85 m): the warning names the
    numeric IK's reason; PD + gravity comes to rest with a steady error."""
    x_d = [1.2, 0.0, 0.4]
    law = law_on(panda, 'operational_pd_gravity', defaults, x_desired=x_d, q_rest=READY)
    warning = law.check_target(x_d)
    assert warning is not None and 'outside the workspace' in warning and 'unreachable' in warning
    run = simulate(law, 4.0, q0=READY, plant_robot=panda)
    late = run.after(3.0)
    err = np.linalg.norm(late.error, axis=1)
    assert err.min() > 0.1 and err.max() - err.min() < 1e-4
    assert np.all(np.isfinite(run.effort))


def test_orientation_error_is_eq_3_91_and_takes_the_short_way():
    rng = np.random.default_rng(3)
    for _ in range(20):
        A = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        A = A * np.sign(np.linalg.det(A))
        B = A @ rz(rng.uniform(-3.0, 3.0))
        qd, qe = quaternion(A), quaternion(B)
        if qd @ qe < 0.0:                            # the same rotations, consistently signed
            qe = -qe
        textbook = qe[0] * qd[1:] - qd[0] * qe[1:] - np.cross(qd[1:], qe[1:])
        np.testing.assert_allclose(orientation_error(A, B), textbook, atol=1e-12)
        theta = rotation_vector(A @ B.T)
        np.testing.assert_allclose(orientation_error(A, B),
                                   math.sin(np.linalg.norm(theta) / 2) * theta
                                   / np.linalg.norm(theta), atol=1e-12)
    flip = np.diag([1.0, -1.0, -1.0])                # eta = 0: the sign of eps is a choice
    np.testing.assert_allclose(orientation_error(flip, flip), 0.0, atol=1e-15)


def test_null_space_leaves_the_task_unchanged(panda, defaults):
    """J (I - J# J) = 0, and the posture changes y or u but not the task's
    acceleration (inverse dynamics) or force (PD + gravity)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = READY + rng.uniform(-0.3, 0.3, 7)
        qd = rng.uniform(-0.5, 0.5, 7)
        J = panda.jacobian(q)[:3]
        B = panda.mass_matrix(q)
        assert damping(J) == 0.0
        Jh = dynamically_consistent_inverse(J, B)
        np.testing.assert_allclose(J @ (np.eye(7) - Jh @ J), 0.0, atol=1e-12)
        np.testing.assert_allclose(J @ Jh, np.eye(3), atol=1e-12)
        Jp = damped_pinv(J)
        np.testing.assert_allclose(Jp.T @ (np.eye(7) - J.T @ Jp.T), 0.0, atol=1e-12)
        m = Measurement(0.0, q, qd)
        for name, task_of in (('operational_inverse_dynamics',
                               lambda u: J @ panda.forward_dynamics(q, qd, u)),
                              ('operational_pd_gravity',
                               lambda u: Jp.T @ (np.asarray(u) - panda.gravity(q)))):
            x_d = panda.ee_position(q) + [0.02, -0.01, 0.01]     # efforts well inside the limits
            with_posture = law_on(panda, name, defaults, x_desired=x_d, q_rest=READY)
            without = law_on(panda, name, defaults, x_desired=x_d, q_rest=READY,
                             posture_kp=[0.0], posture_kd=[0.0])
            u1, u0 = with_posture.compute(m).effort, without.compute(m).effort
            assert np.all(np.abs(np.asarray(u1)) < 0.9 * panda.effort_limit)   # not clipped
            assert np.linalg.norm(np.subtract(u1, u0)) > 1e-3, name
            np.testing.assert_allclose(task_of(u1), task_of(u0), atol=1e-9, err_msg=name)


@pytest.mark.parametrize('name', ['operational_inverse_dynamics', 'operational_pd_gravity'])
def test_posture_converges_in_the_null_space(panda, defaults, simulate, name):
    """Holding the end-effector still, the arm moves along its self-motion toward
    q_rest: the null-space component of q_rest - q goes to zero; without posture
    gains it does not."""
    x_d = panda.ee_position(READY)
    q_rest = READY + np.array([0.4, 0.0, -0.4, 0.0, 0.3, 0.0, 0.0])

    def null_error(q):
        """|N (q_rest - q)|: the projector of the law's posture term (the
        dynamically consistent one, or the kinematic I - J^+ J of PD + gravity,
        whose equilibrium is (I - J^T J^+T) K_Pn (q_rest - q) = 0)."""
        J = panda.jacobian(q)[:3]
        inverse = (dynamically_consistent_inverse(J, panda.mass_matrix(q))
                   if name == 'operational_inverse_dynamics' else damped_pinv(J))
        return float(np.linalg.norm((np.eye(7) - inverse @ J) @ (q_rest - q)))

    law = law_on(panda, name, defaults, x_desired=x_d, q_rest=q_rest)
    run = simulate(law, 6.0, q0=READY, plant_robot=panda)
    assert null_error(READY) > 0.1
    assert null_error(run.q[-1]) < 1e-3
    np.testing.assert_allclose(panda.ee_position(run.q[-1]), x_d, atol=1e-3)
    assert margin(panda, run.q) > 0.05
    still = law_on(panda, name, defaults, x_desired=x_d, q_rest=q_rest,
                   posture_kp=[0.0], posture_kd=[0.0])
    run0 = simulate(still, 1.0, q0=READY, plant_robot=panda)
    assert np.abs(run0.q[-1] - READY).max() < 1e-6


@pytest.mark.parametrize('name', ['operational_pd_gravity', 'operational_inverse_dynamics',
                                  'impedance'])
def test_planar_arm_with_task_axes_xz(planar, defaults, simulate, name):
    x_d = [0.4, 0.0, 0.3]
    extra = {'kp': [400.0, 400.0], 'kd': [28.0, 28.0], 'md': [1.0]} if name == 'impedance' else {}
    law = law_on(planar, name, defaults, x_desired=x_d, task_axes='zx', **extra)
    assert law.axes == (0, 2) and law.k == 2
    assert law.check_target(x_d) is None
    run = simulate(law, 3.0, q0=np.array([0.3, 0.8]), plant_robot=planar)
    assert run.error.shape[1] == 2                   # ~/state: x then z
    np.testing.assert_allclose(run.x[-1], planar.ee_position(run.q[-1])[[0, 2]], atol=1e-12)
    np.testing.assert_allclose(planar.ee_position(run.q[-1]), x_d, atol=1e-3)
    assert margin(planar, run.q) > 0.05


@pytest.mark.parametrize('name, force', [
    ('force_inner_position', 10.0), ('force_inner_velocity', 10.0),
    ('parallel_force_position', 10.0), ('hybrid_force_motion', 10.0),
    ('impedance', 50.0 / 3), ('admittance', 50.0 / 3), ('compliance', 100.0 / 3)])
def test_planar_arm_interaction_laws_on_a_floor(planar, defaults, simulate, name, force):
    """task_axes xz in contact: a floor 5 cm below the end-effector (normal +z,
    2000 N/m), x_desired 10 cm down and 5 cm along x: the textbook's force
    (PI force laws: f_desired; springs in series otherwise), x_d's x held."""
    q0 = np.array([0.3, 0.8])
    x0 = planar.ee_position(q0)
    x_d = x0 + [0.05, 0.0, -0.1]
    floor = Wall((0.0, 0.0, float(x0[2]) - 0.05), (0.0, 0.0, 1.0), 2000.0, 20.0)
    given = {'f_desired': [0.0, 0.0, 10.0]} if 'f_desired' in LAWS[name].parameters else {}
    law = law_on(planar, name, defaults, x_desired=x_d, task_axes='xz', **given)
    law.set_reference(point_to_point(x0, x_d, 0.0, 1.0))
    run = simulate(law, 4.0, wall=floor, q0=q0, plant_robot=planar)
    np.testing.assert_allclose(run.force[-1], [0.0, 0.0, force], atol=0.02)
    assert abs(planar.ee_position(run.q[-1])[0] - x_d[0]) < 1e-3
    assert run.error.shape[1] == 2


def test_refusals_name_the_reason(planar, panda, defaults):
    op = 'operational_pd_gravity'
    with pytest.raises(ParameterValueError, match=(
            r'a 3-D position task needs at least 3 joints; this arm has 2: choose at most 2 '
            r'task_axes, e\.g\. xz')):
        law_on(planar, op, defaults)
    for name in TASK_LAWS:                          # every task law, the same reason
        with pytest.raises(ParameterValueError, match='needs at least 3 joints; this arm has 2'):
            law_on(planar, name, defaults)
    with pytest.raises(ParameterValueError, match='orientation needs 6 joints; this arm has 2'):
        law_on(planar, op, defaults, task_axes='xz', orientation_desired=np.eye(3).reshape(-1))
    with pytest.raises(ParameterValueError, match='orientation_desired must be a rotation'):
        law_on(panda, op, defaults, orientation_desired=[1.0] * 9)
    for axes in ('xx', 'xw', '', 'xyzx'):
        with pytest.raises(ParameterValueError, match='task_axes must be distinct letters'):
            law_on(panda, op, defaults, task_axes=axes)
    with pytest.raises(ParameterValueError,
                       match=r'kp must have 1, 2 \(one per task axis xz\) or 3 values, got 4'):
        law_on(planar, op, defaults, task_axes='xz', kp=[1.0, 2.0, 3.0, 4.0])
    with pytest.raises(ParameterValueError, match='q_rest must have 7 values, got 3'):
        law_on(panda, op, defaults, q_rest=[0.0, 0.0, 0.0])
    with pytest.raises(ParameterValueError, match='posture_kd must have 7 values, got 2'):
        law_on(panda, op, defaults, posture_kd=[1.0, 2.0])
    with pytest.raises(ParameterValueError, match=r'posture_kp must be >= 0.0, got \[-1.0'):
        law_on(panda, op, defaults, posture_kp=[-1.0])
    with pytest.raises(ParameterValueError, match=r'md must be > 0, got \[0.0\]'):
        law_on(planar, 'impedance', defaults, task_axes='x', md=[0.0])


def test_adaptive_declares_what_it_needs(tmp_path, robot, panda):
    assert LAWS['adaptive'].unsupported(robot) is None
    assert LAWS['adaptive'].unsupported(panda) is None
    doc = yaml.safe_load(open(robot.params.source))
    doc['joints'][0]['motor'] = {'gear_ratio': 50.0, 'rotor_inertia': 1e-5, 'rotor_mass': 0.0}
    (tmp_path / 'motors.yaml').write_text(yaml.safe_dump(doc))
    why = LAWS['adaptive'].unsupported(load_robot(tmp_path / 'motors.yaml'))
    assert why is not None and 'regressor' in why and 'motor' in why


def test_adaptive_runs_on_the_panda_with_one_gain_for_every_joint(panda, defaults, simulate):
    """Slotine-Li on 7 joints (the regressor of any chain), lambda as one value
    for every joint; the error goes to zero with the exact model. (kd per joint:
    the wrist's inertia, 0.005 kg m^2 for joint 7, takes K_D <~ 5 at 1 kHz.)"""
    law = LAWS['adaptive'](panda, kd=[20.0, 20.0, 20.0, 20.0, 2.0, 2.0, 1.0],
                           adaptation_gain=defaults('adaptive')['adaptation_gain'],
                           q_desired=READY + 0.1, **{'lambda': [5.0]})
    np.testing.assert_array_equal(law.lam, np.full(7, 5.0))
    run = simulate(law, 4.0, q0=READY, plant_robot=panda)
    assert np.abs(run.error[-1]).max() < 1e-3
    with pytest.raises(ParameterValueError, match='kd must have 7 values, got 2'):
        LAWS['adaptive'](panda, kd=[1.0, 2.0], adaptation_gain=[0.0] * 10, **{'lambda': [5.0]})
