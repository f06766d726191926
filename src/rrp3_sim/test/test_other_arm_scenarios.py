"""The scenarios of the other shipped arms (config/scenarios/other_arms/): found
by name, installed, and sound for their arm, checked with the model itself.

Each file is read as YAML (its top-level `robot:` key is the n-joint runner's
format) and its robot loaded from `robot.description_file`. Targets and start
lie inside the joint limits, vectors have one value per joint (or per task
axis), the point targets are reachable, and a short simulation with the
simulator's integrator (`rrp3_sim.plant.Plant`) under the scenario's law,
written here from the textbook (quintic reference, PD + gravity, inverse
dynamics, passive compliance; a null-space damping for the redundant arm),
stays inside the effort and velocity limits, hits no joint stop and reaches
its target.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from rrp3_description import load_robot
from rrp3_sim.plant import Plant
from rrp3_sim.scenario import (OTHER_ARMS, find_scenario, other_arm_scenarios, scenario_name,
                               shipped_scenarios)
from rrp3_sim.wall import Wall

ARMS = {'planar2r': 2, 'panda': 7}
LAWS = ('joint_pd_gravity', 'joint_inverse_dynamics', 'operational_pd_gravity',
        'compliance_passive')
NAMES = [f'{arm}_{law}' for arm in ARMS for law in LAWS]


def _doc(name):
    return yaml.safe_load(find_scenario(name).read_text())


def _robot(doc):
    r = doc['robot']
    return load_robot(r['description_file'], tip_link=r.get('tip_link'))


def test_every_arm_has_the_four_scenarios_found_by_name_and_stem_beside_the_report():
    paths = other_arm_scenarios()
    assert sorted(scenario_name(p) for p in paths) == sorted(NAMES)
    assert all(p.parent.name == OTHER_ARMS and p.stem == scenario_name(p) for p in paths)
    assert len(shipped_scenarios()) == 16                   # the report's, as they were
    assert not set(paths) & set(shipped_scenarios())
    for p in paths:
        assert find_scenario(p.stem) == p


def _quintic(p0, p1, T, t):
    if T <= 0 or t >= T:
        return p1, 0 * p1, 0 * p1
    s = t / T
    a = 10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5
    da = (30 * s ** 2 - 60 * s ** 3 + 30 * s ** 4) / T
    dda = (60 * s - 180 * s ** 2 + 120 * s ** 3) / T ** 2
    return p0 + (p1 - p0) * a, (p1 - p0) * da, (p1 - p0) * dda


@pytest.mark.parametrize('name', NAMES)
def test_the_scenario_is_sound_for_its_arm(name):
    doc = _doc(name)
    robot = _robot(doc)
    assert robot.n == ARMS[name.split('_')[0]]
    s, c = doc['simulator'], doc['controller']
    law = c['controller']
    assert law in name or (law == 'compliance' and c['compliance_mode'] == 'passive')
    q0 = np.array(s['initial_positions'], dtype=float)
    assert q0.shape == (robot.n,) and np.all((robot.lower < q0) & (q0 < robot.upper))
    assert len(s['safe_damping']) == robot.n
    axes = ['xyz'.index(a) for a in c.get('task_axes', 'xyz')]
    joint = law.startswith('joint')
    width = robot.n if joint else len(axes)
    kp, kd = np.array(c['kp'], dtype=float), np.array(c['kd'], dtype=float)
    assert kp.shape == kd.shape == (width,) and np.all(kp > 0) and np.all(kd > 0)
    if joint:
        q_d = np.array(c['q_desired'], dtype=float)
        assert q_d.shape == (robot.n,) and np.all((robot.lower < q_d) & (q_d < robot.upper))
    else:
        x_d = np.array(c['x_desired'], dtype=float)
        assert x_d.shape == (3,)
        if law != 'compliance':            # a compliance target lies behind the wall
            (q_ik, *_) = robot.ik(x_d, q0)
            np.testing.assert_allclose(robot.ee_position(q_ik), x_d, atol=1e-6)
    w = s.get('wall')
    wall = Wall(tuple(w['point']), tuple(w['normal']), w['stiffness'], w['damping']) if w else None
    plant = Plant(robot, wall=wall, q0=q0)
    T = float(c.get('trajectory_duration', 0.0))
    x0 = robot.ee_position(q0)[axes]
    peak = np.zeros(robot.n)
    speed = np.zeros(robot.n)
    stops = 0
    for k in range(int(round(doc['duration'] * 1000))):
        t, q, qd = k * 1e-3, plant.q, plant.qd
        if law == 'joint_pd_gravity':
            qr, qdr, _ = _quintic(q0, q_d, T, t)
            u = kp * (qr - q) + kd * (qdr - qd) + robot.gravity(q)
        elif law == 'joint_inverse_dynamics':
            qr, qdr, qddr = _quintic(q0, q_d, T, t)
            u = robot.inverse_dynamics(q, qd, qddr + kd * (qdr - qd) + kp * (qr - q))
        else:
            xr, xdr, _ = _quintic(x0, x_d[axes], T, t)
            J = robot.jacobian(q)[axes]
            u = J.T @ (kp * (xr - robot.ee_position(q)[axes]) + kd * (xdr - J @ qd)) \
                + robot.gravity(q)
            if robot.n > len(axes):       # redundant: damp the null space toward the start
                N = np.eye(robot.n) - np.linalg.pinv(J) @ J
                u = u + N.T @ (10.0 * (q0 - q) - 2.0 * qd)
        peak = np.maximum(peak, np.abs(u))
        speed = np.maximum(speed, np.abs(qd))
        plant.step(u)
        stops += bool(np.any((plant.q <= robot.lower) | (plant.q >= robot.upper)))
    assert np.all(peak < 0.9 * robot.effort_limit), (peak / robot.effort_limit).round(3).tolist()
    assert np.all(speed < robot.velocity_limit), (speed / robot.velocity_limit).round(3).tolist()
    assert stops == 0
    if joint:
        assert np.max(np.abs(plant.q - q_d)) < 1e-3
    elif law == 'compliance':              # at theory's equilibrium (K_P + K n n^T) x_e = ...
        n = np.array(w['normal'], dtype=float)
        n = n / np.linalg.norm(n)
        P, nn = np.diag(kp), w['stiffness'] * np.outer(n[axes], n[axes])
        x_e = np.linalg.solve(P + nn, P @ x_d[axes] + nn @ np.array(w['point'])[axes])
        assert np.max(np.abs(robot.ee_position(plant.q)[axes] - x_e)) < 0.01
        assert np.linalg.norm(plant.contact_force) > 5.0
    else:
        assert np.max(np.abs(robot.ee_position(plant.q) - x_d)) < 1e-3
