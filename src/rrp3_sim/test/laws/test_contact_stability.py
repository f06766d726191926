"""Every task-space law's default gains are stable against the wall, 500..5000 N/m, at 1 kHz."""
import numpy as np
import pytest

from rrp3_controllers.laws import LAWS

TASK_LAWS = ('operational_pd_gravity', 'operational_inverse_dynamics', 'compliance',
             'force_inner_position', 'force_inner_velocity', 'parallel_force_position')
BEHIND = np.array([0.42, -0.47, 0.17])       # 2 cm behind the default wall's plane


@pytest.mark.parametrize('name', TASK_LAWS)
@pytest.mark.parametrize('K', (500.0, 5000.0))
def test_default_gains_come_to_rest_in_contact(name, K, robot, defaults, simulate, wall):
    law = LAWS[name](robot, **defaults(name))
    run = simulate(law, 3.0, wall=wall.of(K), target=BEHIND)
    assert np.all(np.isfinite(run.effort)) and np.all(np.abs(run.effort) <= robot.effort_limit)
    late = run.after(2.5)
    # At rest, pressed against the wall.
    q, x, f = late.q[-1], late.x[-1], late.force[-1]
    assert np.max(np.abs(np.diff(late.q, axis=0))) < 1e-7          # |q'| < 1e-4 per s
    assert f @ wall.normal > 1.0
    np.testing.assert_allclose(f, K * wall.normal * ((wall.point - x) @ wall.normal), rtol=1e-4)
    if name == 'operational_inverse_dynamics':
        # No force feedback: at rest y = -B^-1 J^T f, i.e. f = -Lambda(q) K_P x~ with
        # Lambda = (J B^-1 J^T)^-1 the task-space inertia (Siciliano eq. 7.132).
        J = robot.jacobian(q)[:3]
        lam = np.linalg.inv(J @ np.linalg.solve(robot.mass_matrix(q), J.T))
        np.testing.assert_allclose(f, -lam @ (law.kp * (BEHIND - x)), rtol=1e-5, atol=1e-6)
