"""The plant alone: energy, stops, wall, saturation, divergence, determinism."""
import math

import numpy as np
import pytest

from rrp3_description import load_robot
from rrp3_sim.plant import Plant, PlantDiverged, PlantError, step_ns_for_rate
from rrp3_sim.sensor import ForceSensor
from rrp3_sim.wall import Wall, WallError


@pytest.fixture(scope='module')
def robot():
    return load_robot()


@pytest.mark.parametrize('integrator, tol', [('rk4', 1e-6), ('semi_implicit_euler', 1e-2)])
def test_energy_is_conserved_without_effort_friction_or_wall(robot, integrator, tol):
    plant = Plant(robot, 1_000_000, integrator, q0=[0.0, -0.28, -math.pi / 4])
    e0 = plant.total_energy()
    energies = []
    for _ in range(5000):          # 5 s at 1 kHz
        plant.step(np.zeros(3))
        energies.append(plant.total_energy())
    drift = max(abs(e - e0) for e in energies) / abs(e0)
    assert drift < tol
    # The arm really moved (this is no test of a resting arm).
    assert abs(plant.q[2] + math.pi / 4) > 0.5


def test_prismatic_stroke_holds_at_full_speed(robot):
    # Full effort outward, starting fast: the stop must hold every step.
    lim = robot.effort_limit
    for sign, bound in ((+1.0, robot.upper[1]), (-1.0, robot.lower[1])):
        plant = Plant(robot, q0=[0.0, -0.15, 0.0], qd0=[0.0, sign * 50.0, 0.0])
        for _ in range(200):
            plant.step([0.0, sign * lim[1], 0.0])
            assert robot.lower[1] <= plant.q[1] <= robot.upper[1]
        assert plant.q[1] == bound
        assert plant.qd[1] == 0.0


def test_effort_is_saturated_to_the_description_limits(robot):
    plant = Plant(robot, q0=[0.0, -0.15, 0.0])
    plant.step([1e6, -1e6, 0.5])
    assert plant.effort.tolist() == [robot.effort_limit[0], -robot.effort_limit[1], 0.5]


def test_wall_force_is_stiffness_times_penetration_and_unilateral():
    w = Wall((0.0, -0.45, 0.0), (0.0, 2.0, 0.0), stiffness=1000.0, damping=50.0)
    assert w.normal == (0.0, 1.0, 0.0)
    f = w.force(np.array([0.1, -0.46, 0.3]), np.zeros(3))
    np.testing.assert_allclose(f, [0.0, 1000.0 * 0.01, 0.0])
    assert w.force(np.array([0.0, -0.44, 0.0]), np.zeros(3)) is None      # outside
    # Retreating fast: the damper would pull; a wall never pulls.
    assert w.force(np.array([0.0, -0.451, 0.0]), np.array([0.0, 1.0, 0.0])) is None


@pytest.mark.parametrize('kwargs, word', [
    (dict(point=(0, 0), normal=(0, 1, 0), stiffness=1.0), 'point'),
    (dict(point=(0, 0, 0), normal=(0, 0, 0), stiffness=1.0), 'non-zero'),
    (dict(point=(0, 0, 0), normal=(0, 1, 0), stiffness=-1.0), 'stiffness'),
    (dict(point=(0, 0, 0), normal=(0, 1, 0), stiffness=1.0, damping=math.nan), 'damping'),
])
def test_bad_wall_parameters_are_named(kwargs, word):
    with pytest.raises(WallError, match=word):
        Wall(**kwargs)


def test_contact_at_rest_matches_stiffness_times_penetration(robot):
    # Push the end-effector into a wall below it (pushing q2 up moves it to
    # -y) and hold the other joints with a PD; once it settles, the wall's
    # force is K * penetration along the normal, with no damping left.
    q0 = np.array([0.0, -0.15, 0.0])
    p0 = robot.ee_position(q0)
    k = 2000.0
    wall = Wall(tuple(p0 - [0.0, 0.01, 0.0]), (0.0, 1.0, 0.0), k, damping=40.0)
    plant = Plant(robot, q0=q0, wall=wall)
    kp, kd = np.array([100.0, 0.0, 25.0]), np.array([20.0, 20.0, 5.0])
    push = np.array([0.0, 30.0, 0.0])       # N on the prismatic joint
    for _ in range(4000):
        plant.step(robot.gravity(plant.q) + kp * (q0 - plant.q) - kd * plant.qd + push)
    delta = wall.penetration(robot.ee_position(plant.q))
    assert delta > 1e-3
    np.testing.assert_allclose(plant.contact_force, k * delta * wall.n, rtol=1e-6, atol=1e-9)
    assert np.linalg.norm(plant.qd) < 1e-6


def test_divergence_keeps_the_last_finite_state(robot):
    nan_robot = _NanRobot(robot)
    plant = Plant(nan_robot, q0=[0.0, -0.15, 0.0])
    plant.step(np.zeros(3))
    q, qd = plant.q.copy(), plant.qd.copy()
    assert np.all(np.isfinite(q)) and plant.k == 1
    nan_robot.diverge = True
    with pytest.raises(PlantDiverged, match='non-finite state after step 2'):
        plant.step(np.zeros(3))
    assert np.array_equal(plant.q, q) and np.array_equal(plant.qd, qd)
    assert plant.k == 1


class _NanRobot:
    """The robot, whose forward dynamics (and so its RK4 steps) turns NaN once
    ``diverge`` is set."""

    def __init__(self, robot):
        self._r = robot
        self.diverge = False

    def __getattr__(self, name):
        return getattr(self._r, name)

    def kernel(self, name, *args):
        fn = self._r.kernel(name, *args)
        size = {'forward_dynamics': 3, 'rk4_step': 6, 'rk4_step_wall': 6}.get(name)
        if size is None:
            return fn
        return lambda *groups: (math.nan,) * size if self.diverge else fn(*groups)


def test_same_inputs_give_bit_identical_runs(robot):
    def run():
        wall = Wall((0.0, -0.45, 0.15), (0.0, 1.0, 0.0), 2000.0, 20.0)
        p = Plant(robot, q0=[0.1, -0.1, 0.2], wall=wall)
        out = []
        for k in range(500):
            p.step([math.sin(k * 0.01), -5.0, 0.1])
            out.append(p.q.tobytes() + p.qd.tobytes())
        return out
    assert run() == run()


def test_initial_state_outside_limits_is_refused(robot):
    with pytest.raises(PlantError, match=r'initial_positions\[1\] = 0.1 is outside'):
        Plant(robot, q0=[0.0, 0.1, 0.0])


def test_step_of_a_rate_is_exact():
    assert step_ns_for_rate(1000.0) == 1_000_000
    assert step_ns_for_rate(250.0) == 4_000_000
    with pytest.raises(PlantError, match='rate'):
        step_ns_for_rate(0.0)


def test_force_sensor_filter_and_noise_are_reproducible():
    f = np.array([0.0, 10.0, 0.0])
    s = ForceSensor(1e-3, filter_cutoff=10.0)
    s.measure(np.zeros(3))
    y = [s.measure(f)[1] for _ in range(200)]
    # A first-order step response: 1 - exp(-k h / tau), tau = 1 / (2 pi f_c).
    tau = 1.0 / (2.0 * math.pi * 10.0)
    expected = [10.0 * (1.0 - math.exp(-(k + 1) * 1e-3 / tau)) for k in range(200)]
    np.testing.assert_allclose(y, expected, rtol=1e-9)
    a, b = ForceSensor(1e-3, noise_std=0.5, seed=3), ForceSensor(1e-3, noise_std=0.5, seed=3)
    ra = np.array([a.measure(f) for _ in range(2000)])
    rb = np.array([b.measure(f) for _ in range(2000)])
    assert np.array_equal(ra, rb)
    assert ra[:, 1].std() == pytest.approx(0.5, rel=0.1)


@pytest.mark.parametrize('integrator', ['rk4', 'semi_implicit_euler'])
def test_step_is_its_integrator_on_the_public_model_bit_for_bit(robot, integrator):
    """In and out of contact, the step (RK4: the generated rk4_step kernels;
    semi-implicit Euler: Python, its stage reusing the last contact force)
    equals its integrator written with Plant.acceleration (which computes the
    wall's force afresh with rrp3_sim.wall), and a wall replaced between
    steps (a parameter change) is the one the next step uses."""
    q0 = np.array([0.0, -0.15, 0.0])
    p0 = robot.ee_position(q0)            # pushing q2 up moves the end-effector to -y
    wall = Wall(tuple(p0 - [0.0, 0.005, 0.0]), (0.0, 1.0, 0.0), 2000.0, 20.0)
    plant = Plant(robot, integrator=integrator, q0=q0, wall=wall)
    q, qd, h = plant.q, plant.qd, plant.h
    contacts = 0
    for k in range(600):
        if k == 300:
            plant.wall = Wall(tuple(p0 - [0.0, 0.002, 0.0]), (0.0, 1.0, 0.0), 5000.0, 0.0)
        u = robot.gravity(q) + [0.1 * math.sin(k * 0.01), 30.0 if k < 450 else -30.0, 0.0]
        acc = lambda x, v: plant.acceleration(x, v, u)  # noqa: E731
        if integrator == 'rk4':
            a1 = acc(q, qd)
            v2 = qd + 0.5 * h * a1
            a2 = acc(q + 0.5 * h * qd, v2)
            v3 = qd + 0.5 * h * a2
            a3 = acc(q + 0.5 * h * v2, v3)
            v4 = qd + h * a3
            a4 = acc(q + h * v3, v4)
            q, qd = (q + h / 6.0 * (qd + 2.0 * (v2 + v3) + v4),
                     qd + h / 6.0 * (a1 + 2.0 * (a2 + a3) + a4))
        else:
            qd = qd + h * acc(q, qd)
            q = q + h * qd
        lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
        qd = np.where(((q < lo) & (qd < 0.0)) | ((q > hi) & (qd > 0.0)), 0.0, qd)
        q = np.clip(q, lo, hi)
        plant.step(u)
        np.testing.assert_array_equal(plant.q, q)
        np.testing.assert_array_equal(plant.qd, qd)
        f = plant.wall_force(q, qd)
        np.testing.assert_array_equal(plant.contact_force, np.zeros(3) if f is None else f)
        contacts += f is not None
    assert 50 < contacts < 550          # both in and out of contact
