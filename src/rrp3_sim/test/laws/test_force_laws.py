"""Force control (report 5.6): steady states against the textbook's, wall stiffness 500-5000 N/m."""
import numpy as np
import pytest

from rrp3_controllers.laws import LAWS, Measurement
from rrp3_controllers.laws.force import INTEGRAL_LIMIT

STIFFNESSES = (500.0, 1000.0, 2000.0, 5000.0)
F_D = np.array([0.0, 10.0, 0.0])       # 10 N against the default wall (outward normal +y)
ON_WALL = np.array([0.40, -0.45, 0.15])
#: In front of the wall (1.5 cm) and off the start in the plane: the force loop
#: must bring the arm to the wall, the position loop hold x and z.
IN_FRONT = np.array([0.42, -0.435, 0.17])


def make(name, defaults, robot, **over):
    p = defaults(name)
    p.update(over)
    return LAWS[name](robot, **p)


def p_steady_state(kf, K, n, x_d, x_r, f_d):
    """Inner position loop, C_F = K_F (Siciliano eq. 9.53 with x_F = x_d + K_F (f_d - f_e)):
    at rest x_e = x_F, f = K n n^T (x_r - x_e)."""
    Kw = K * np.outer(n, n)
    KF = np.diag(kf)
    x = np.linalg.solve(np.eye(3) + KF @ Kw, x_d + KF @ (Kw @ x_r - f_d))
    return x, Kw @ (x_r - x)


@pytest.mark.parametrize('K', STIFFNESSES)
def test_inner_position_P_leaves_the_analytic_force_error(K, robot, defaults, simulate, wall):
    law = make('force_inner_position', defaults, robot, ki=[0.0] * 3)
    run = simulate(law, 3.0, wall=wall.of(K), target=ON_WALL)
    x_e, f_e = p_steady_state(law.kf, K, wall.normal, ON_WALL, wall.point, F_D)
    kf = law.kf[1]
    # Along n: f_d - f = (f_d - K (x_r - x_d).n) / (1 + k_F K); here x_d is on the wall.
    error = (F_D[1] - K * (wall.point - ON_WALL)[1]) / (1 + kf * K)
    assert F_D[1] - f_e[1] == pytest.approx(error)
    assert error > 1.0                                  # a real, non-zero error
    assert F_D[1] - run.force[-1][1] == pytest.approx(error, rel=1e-4)
    np.testing.assert_allclose(run.x[-1], x_e, atol=1e-7)


@pytest.mark.parametrize('name', ('force_inner_position', 'force_inner_velocity',
                                  'parallel_force_position'))
@pytest.mark.parametrize('K, x_d', [(K, ON_WALL) for K in STIFFNESSES]
                         + [(K, IN_FRONT) for K in (500.0, 5000.0)],
                         ids=[f'on_wall-{K:g}' for K in STIFFNESSES]
                         + [f'in_front-{K:g}' for K in (500.0, 5000.0)])
def test_default_gains_regulate_the_force_exactly(name, K, x_d, robot, defaults, simulate, wall):
    law = make(name, defaults, robot)
    run = simulate(law, 3.5, wall=wall.of(K), target=x_d)
    late = run.after(3.0)
    assert np.max(np.abs(late.force - F_D)) < 1e-3 * np.linalg.norm(F_D)
    # The free directions hold x_desired: the in-plane position is x_d's projection ...
    P = np.eye(3) - np.outer(wall.normal, wall.normal)
    assert np.max(np.abs((late.x - x_d) @ P)) < 1e-6
    # ... and along the normal the wall decides: x = x_r - f_d / K.
    assert np.max(np.abs(late.x[:, 1] - (wall.point[1] - F_D[1] / K))) < 1e-6
    assert np.all(np.abs(run.effort) <= robot.effort_limit)


@pytest.mark.parametrize('name', ('force_inner_position', 'force_inner_velocity',
                                  'parallel_force_position'))
@pytest.mark.parametrize('f', (3.0, 30.0))
def test_small_and_large_forces_on_soft_and_stiff_walls(name, f, robot, defaults, simulate, wall):
    for K in (500.0, 5000.0):
        law = make(name, defaults, robot, f_desired=[0.0, f, 0.0])
        run = simulate(law, 4.0, wall=wall.of(K), target=ON_WALL)
        assert abs(run.force[-1][1] - f) < 1e-3 * f, (K, run.force[-1])


def test_force_along_a_tilted_wall(robot, defaults, simulate, wall):
    """A wall whose normal is no base axis: force along it, position in its plane."""
    n = np.array([0.3, 1.0, 0.0]) / np.linalg.norm([0.3, 1.0, 0.0])
    w = wall.of(2000.0, point=ON_WALL, normal=n)       # through x_d, tilted about z
    law = make('parallel_force_position', defaults, robot, f_desired=(10.0 * n).tolist())
    run = simulate(law, 5.0, wall=w, target=ON_WALL)
    np.testing.assert_allclose(run.force[-1], 10.0 * n, atol=1e-3)
    P = np.eye(3) - np.outer(n, n)
    np.testing.assert_allclose(P @ run.x[-1], P @ ON_WALL, atol=1e-5)


def test_inner_velocity_with_zero_force_holds_x_desired(robot, defaults, simulate):
    law = make('force_inner_velocity', defaults, robot, f_desired=[0.0, 0.0, 0.0])
    target = np.array([0.43, -0.36, 0.18])
    run = simulate(law, 3.0, target=target)
    np.testing.assert_allclose(run.x[-1], target, atol=1e-6)


def test_integrator_is_clamped_without_contact(robot, defaults, simulate):
    """Anti-windup: no wall, so the force error never vanishes; the integral term
    stops at INTEGRAL_LIMIT and the arm at x_d + K_F (0 - f_d) - INTEGRAL_LIMIT n."""
    law = make('force_inner_position', defaults, robot)
    x_d = np.array([0.4, -0.33, 0.15])
    run = simulate(law, 5.0, target=x_d)
    np.testing.assert_allclose(law.integrator.value, [0.0, -INTEGRAL_LIMIT, 0.0])
    expected = x_d - law.kf * F_D + law.integrator.value
    robot.ik(expected)              # reachable, so the arm really gets there
    np.testing.assert_allclose(run.x[-1], expected, atol=1e-6)


def test_state_carries_over_a_gain_change_and_reset_clears_it(robot, defaults, simulate, wall):
    law = make('force_inner_position', defaults, robot)
    simulate(law, 1.0, wall=wall.of(2000.0), target=ON_WALL)
    assert np.any(law.integrator.value != 0.0)
    new = make('force_inner_position', defaults, robot, kp=[300.0] * 3)
    new.take_state(law)
    np.testing.assert_array_equal(new.integrator.value, law.integrator.value)
    other = make('parallel_force_position', defaults, robot)
    other.take_state(law)           # another law: nothing carried
    assert np.all(other.integrator.value == 0.0)
    new.reset()
    assert np.all(new.integrator.value == 0.0)


def test_wrench_reference_changes_the_force(robot, defaults, simulate, wall):
    law = make('force_inner_velocity', defaults, robot)

    def switch(t, law):
        if abs(t - 2.0) < 1e-9:
            law.set_force_desired([0.0, 20.0, 0.0])
    run = simulate(law, 4.0, wall=wall.of(2000.0), target=ON_WALL, on_step=switch)
    assert abs(run.after(1.5).force[0][1] - 10.0) < 0.1
    assert abs(run.force[-1][1] - 20.0) < 0.02


@pytest.mark.parametrize('name', ('force_inner_position', 'force_inner_velocity',
                                  'parallel_force_position'))
def test_force_law_output_and_missing_measurement(name, robot, defaults):
    law = make(name, defaults, robot)
    law.set_reference(lambda t: (ON_WALL, np.zeros(3), np.zeros(3)))
    q, qd = np.array([0.0, -0.09, 0.0]), np.zeros(3)
    out = law.compute(Measurement(0.0, q, qd, np.array([0.0, 4.0, 0.0])))
    np.testing.assert_array_equal(out.force_desired, F_D)
    np.testing.assert_array_equal(out.force_measured, [0.0, 4.0, 0.0])
    assert np.all(np.isfinite(out.effort))
    with pytest.raises(ValueError, match='force measurement'):
        law.compute(Measurement(0.0, q, qd, None))


def test_inner_loop_cancels_the_contact_force(robot, defaults):
    """u = B y + n + J^T f_e (f_e = -f): the textbook's compensation, sign included."""
    law = make('force_inner_position', defaults, robot, ki=[0.0] * 3)
    law.set_reference(lambda t: (ON_WALL, np.zeros(3), np.zeros(3)))
    q, qd = np.array([0.02, -0.095, 0.03]), np.array([0.1, -0.2, 0.3])
    f = np.array([0.5, 6.0, -0.3])
    u = law.compute(Measurement(0.0, q, qd, f)).effort
    assert np.all(np.abs(u) < robot.effort_limit)       # not clipped
    J = robot.jacobian(q)[:3]
    x = robot.ee_position(q)
    x_F = ON_WALL + law.kf * (f - F_D)
    a = law.kp * (x_F - x) - law.kd * (J @ qd)
    y = np.linalg.solve(J, a / law.md - robot.jacobian_dot(q, qd)[:3] @ qd)
    expected = robot.inverse_dynamics(q, qd, y, f_ext=f)
    np.testing.assert_allclose(u, expected, rtol=1e-10, atol=1e-10)
    # The plant, driven by u in contact with f, accelerates as M_d x'' = a.
    qdd = robot.forward_dynamics(q, qd, u, f_ext=f)
    xdd = J @ qdd + robot.jacobian_dot(q, qd)[:3] @ qd
    np.testing.assert_allclose(law.md * xdd, a, atol=1e-9)
