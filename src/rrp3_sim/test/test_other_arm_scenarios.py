"""The scenarios of the other shipped arms (config/scenarios/other_arms/): found
by name, installed, and sound for their arm, checked with the model itself.

Each file is read as YAML and its robot loaded from `robot.description_file`.
Targets and start lie inside the joint limits, vectors have one value per
joint (or per task axis), the point targets are reachable; then the scenario
runs in fast mode (the suite's own laws, plant and analysis): its efforts stay
inside the effort limits, its speeds inside the velocity limits, no joint
comes within 1 mm/mrad of a stop at any step, every theory row of its metrics
is within tolerance, and it reaches its target.
"""
from __future__ import annotations

import numpy as np
import pytest
import yaml

from rrp3_description import load_robot
from rrp3_sim import fast
from rrp3_sim.bag import read_bag
from rrp3_sim.scenario import (OTHER_ARMS, find_scenario, load_scenario, other_arm_scenarios,
                               scenario_name, shipped_scenarios)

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


@pytest.mark.parametrize('name', NAMES)
def test_the_scenario_is_sound_for_its_arm_and_its_run_meets_theory(name, tmp_path):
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
    # The scenario itself, in fast mode: the suite's laws, plant and analysis.
    m = fast.run(load_scenario(find_scenario(name)), tmp_path / 'run', figures=False)
    assert m['status'] == 'ok', m['reason']
    peak = np.array(m['peak_effort'])
    assert np.all(peak < robot.effort_limit), (peak / robot.effort_limit).round(3).tolist()
    states = read_bag(tmp_path / 'run' / 'bag', ['/joint_states']).topics['/joint_states']
    assert len(states) == round(doc['duration'] * 1000) + 1
    q = np.array([msg.position for _, msg in states])
    qd = np.array([msg.velocity for _, msg in states])
    assert np.all(np.abs(qd) < robot.velocity_limit), \
        (np.abs(qd).max(axis=0) / robot.velocity_limit).round(3).tolist()
    inside = (q > robot.lower + 1e-3) & (q < robot.upper - 1e-3)
    assert inside.all(), ('a joint at a stop', np.argwhere(~inside)[:3].tolist())
    rows = m['theory']
    assert rows and all('within tolerance' in r['agreement'] for r in rows), rows
    if joint:
        assert np.max(np.abs(q[-1] - q_d)) < 1e-3
    elif law == 'compliance':
        assert np.linalg.norm(m['force']['steady_measured']) > 5.0
    else:
        assert np.max(np.abs(robot.ee_position(q[-1]) - x_d)[axes]) < 1e-3


def test_the_readme_three_line_scenario_runs_on_a_urdf(tmp_path):
    """README, "Your own arm, in three lines": its YAML block, with the Panda's
    URDF copied in as my_arm.urdf and its tip for tool0, loads and reaches its
    target in fast mode."""
    import re
    from pathlib import Path
    readme = (Path(__file__).resolve().parents[3] / 'README.md').read_text()
    part = readme.split('### Your own arm, in three lines', 1)[1]
    block = re.search(r'```yaml\n(.*?)```', part, re.S).group(1)
    assert len(block.strip().splitlines()) == 3, block
    panda = load_robot('package://rrp3_description/urdf/panda.urdf')
    (tmp_path / 'my_arm.urdf').write_text(Path(panda.params.source).read_text())
    (tmp_path / 'my_arm.yaml').write_text(block.replace('tool0', 'panda_link8'))
    sc = load_scenario(tmp_path / 'my_arm.yaml')
    m = fast.run(sc, tmp_path / 'run', write_bag=False, figures=False)
    assert m['status'] == 'ok', m['reason']
    rows = m['theory']
    assert rows and all('within tolerance' in r['agreement'] for r in rows), rows
    assert np.max(np.abs(np.array(rows[0]['measured']) - sc.controller['x_desired'])) < 1e-3
