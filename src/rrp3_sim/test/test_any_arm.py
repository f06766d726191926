"""n joints through the suite (issue 22, section 2), in one process: a 2-joint,
the 6-joint Puma 560 (DH) and the 7-joint Panda (URDF) through the scenario
loader, fast mode and the launch helpers, and every bad input they refuse.

The scenarios are test fixtures (fixtures/arms/); the multi-process run of
the Panda, and its fast twin bit for bit, are integration/test_any_arm.py.
"""
from pathlib import Path

import numpy as np
import pytest
import yaml

from rrp3_controllers import settings as cs
from rrp3_controllers.laws import LAWS, JointPDGravity
from rrp3_controllers.laws.base import TASK, ControlLaw, LawOutput
from rrp3_description import load_robot
from rrp3_description.params import load_params
from rrp3_description.paths import resolve_robot_path
from rrp3_description.urdf import generate_urdf
from rrp3_ros.validation import ParameterValueError
from rrp3_sim import fast
from rrp3_sim.launch_args import (LaunchArgumentError, robot_parameters, robot_urdf,
                                  urdf_parameters, viewer_parameters)
from rrp3_sim.scenario import ScenarioError, load_scenario
from rrp3_sim.settings import for_robot, simulator_settings

ARMS = Path(__file__).parent / 'fixtures' / 'arms'
PANDA = 'package://rrp3_description/urdf/panda.urdf'
PUMA = 'package://rrp3_description/config/puma560.yaml'
PANDA_JOINTS = ', '.join(f'panda_joint{i}' for i in range(1, 8))


@pytest.fixture(scope='module')
def panda():
    return load_robot(PANDA)


def _final_q(run) -> np.ndarray:
    return np.array(run.states[-1].position)


@pytest.mark.parametrize('stem, n', [('two_link_joint_pd_gravity', 2),
                                     ('puma560_joint_inverse_dynamics', 6)])
def test_a_2_and_a_6_joint_arm_reach_their_joint_target_in_fast_mode(stem, n):
    sc = load_scenario(ARMS / f'{stem}.yaml')
    run = fast.simulate(sc)
    assert run.diverged is None
    assert len(run.joint_names) == n
    assert all(len(s.position) == n and len(s.effort) == n for s in run.states)
    assert all(a is not None and len(a.effort) == n and len(a.error) == n for a in run.answers)
    np.testing.assert_allclose(_final_q(run), sc.controller['q_desired'], atol=1e-3)
    # The run started at the arm's home (initial_positions not given).
    robot = load_robot(sc.simulator['robot_description_file'],
                       check_inertia=sc.simulator['check_inertia'])
    assert sc.simulator['initial_positions'] == []
    assert list(run.states[0].position) == robot.home.tolist()


def test_the_robot_key_reaches_both_nodes_and_a_section_overrides_it(tmp_path):
    sc = load_scenario(ARMS / 'two_link_joint_pd_gravity.yaml')
    own = str((ARMS / 'two_link.yaml').resolve())      # relative to the scenario file
    assert sc.simulator['robot_description_file'] == own
    assert sc.controller['robot_description_file'] == own
    assert sc.controller['kp'] == [50.0] and sc.controller['kd'] == [5.0]    # bare numbers
    puma = load_scenario(ARMS / 'puma560_joint_inverse_dynamics.yaml')
    assert puma.simulator['check_inertia'] is False and puma.controller['check_inertia'] is False
    assert puma.simulator['robot_description_file'] == PUMA          # a package:// URI as given
    # A mismatch study: the controller believes the report arm, the simulator runs two_link.
    doc = yaml.safe_load((ARMS / 'two_link_joint_pd_gravity.yaml').read_text())
    doc['robot']['description_file'] = own       # absolute: the file is elsewhere
    doc['controller'] = {'controller': 'joint_pd_gravity', 'robot_description_file': '',
                         'q_desired': [0.6, -0.1, 0.4]}
    p = tmp_path / 'mismatch.yaml'
    p.write_text(yaml.safe_dump(doc))
    sc = load_scenario(p)
    assert sc.simulator['robot_description_file'].endswith('two_link.yaml')
    assert sc.controller['robot_description_file'] == ''


def _scenario(tmp_path, **doc) -> Path:
    p = tmp_path / 's.yaml'
    p.write_text(yaml.safe_dump({'duration': 0.1, **doc}))
    return p


PANDA_CTL = {'controller': 'joint_pd_gravity', 'q_desired': [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
             'kp': [100.0], 'kd': [10.0]}


@pytest.mark.parametrize('robot, sim, ctl, words', [
    ({'description_file': 'nowhere.urdf'}, {}, PANDA_CTL, 'robot.description_file: .*nowhere.urdf: '
     'no such file'),
    ({'description_file': PANDA, 'tip': 'x'}, {}, PANDA_CTL, 'robot.tip: unknown key; expected '
     'one of description_file, tip_link, check_inertia'),
    ({'tip_link': 'panda_link8'}, {}, PANDA_CTL, 'robot.description_file: expected a robot YAML'),
    ({'description_file': PANDA, 'check_inertia': 'no'}, {}, PANDA_CTL,
     "robot.check_inertia: expected true or false, got 'no'"),
    ({'description_file': PANDA}, {'initial_positions': [0.0, -0.15, 0.0], 'safe_damping': 1.0},
     PANDA_CTL, f'simulator: initial_positions must have 7 values \\(one per joint of panda: '
     f'{PANDA_JOINTS}\\), got 3'),
    ({'description_file': PANDA}, {'initial_velocities': [0.0, 0.0], 'safe_damping': 1.0},
     PANDA_CTL, 'simulator: initial_velocities must have 7 values'),
    ({'description_file': PANDA}, {'safe_damping': [2.0, 20.0, 0.5]}, PANDA_CTL,
     f"simulator: safe_damping must have 7 values \\(one per joint of panda: {PANDA_JOINTS}\\) "
     "or 1 \\(for every joint\\), got 3: \\[2.0, 20.0, 0.5\\]"),
    ({'description_file': PANDA}, {'safe_damping': 1.0, 'friction_viscous': [0.1, 0.1]},
     PANDA_CTL, 'simulator: friction_viscous must have 7 values'),
    ({'description_file': PANDA}, {'safe_damping': 1.0}, {**PANDA_CTL, 'kp': [100.0, 400.0, 25.0]},
     f"controller: kp must have 7 values \\(one per joint of panda: {PANDA_JOINTS}\\) or 1 "
     "\\(for every joint\\), got 3: \\[100.0, 400.0, 25.0\\] \\(3 values are the report arm's "
     "default: give kp for this arm\\)"),
    ({'description_file': PANDA}, {'safe_damping': 1.0}, {**PANDA_CTL, 'kd': [1.0, 2.0]},
     'controller: kd must have 7 values .* or 1 \\(for every joint\\), got 2: \\[1.0, 2.0\\]$'),
    ({'description_file': PANDA}, {'safe_damping': 1.0}, {k: v for k, v in PANDA_CTL.items()
                                                          if k != 'q_desired'},
     f"controller: q_desired must have 7 values \\(one per joint of panda: {PANDA_JOINTS}\\), "
     "got 3: \\[0.5, -0.1, 0.5\\] \\(3 values are the report arm's default: give q_desired"),
    ({'description_file': PANDA}, {'safe_damping': 1.0},
     {**PANDA_CTL, 'q_desired': [0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]},
     'controller: q_desired = .* is outside the joint limits .*panda_joint4 = 0 outside '
     '\\[-3.0718, -0.0698\\]'),
    ({'description_file': PUMA}, {'safe_damping': 1.0}, PANDA_CTL,
     'simulator: robot_description_file: .*check_inertia=False'),
])
def test_bad_per_joint_input_is_refused_naming_the_parameter_the_robot_and_its_joints(
        tmp_path, robot, sim, ctl, words):
    with pytest.raises(ScenarioError, match=words):
        load_scenario(_scenario(tmp_path, robot=robot, simulator=sim, controller=ctl))


def test_settings_refuse_wrong_lengths_with_the_joint_names(panda):
    s = simulator_settings({'initial_positions': [0.1] * 7, 'safe_damping': [1.0] * 7})
    sized = for_robot(s, panda)
    assert sized.q0.tolist() == [0.1] * 7 and sized.qd0.tolist() == [0.0] * 7
    assert for_robot(sized, panda) is sized
    one = for_robot(simulator_settings({'safe_damping': [3.0]}), panda)
    assert one.safe_damping.tolist() == [3.0] * 7 and one.q0.tolist() == panda.home.tolist()
    report = for_robot(simulator_settings({}), load_robot())
    assert report.q0.tolist() == [0.0, -0.15, 0.0]       # the old default: the home
    assert report.safe_damping.tolist() == [2.0, 20.0, 0.5]   # robot.yaml's hold_damping
    derived = for_robot(simulator_settings({}), panda)      # a URDF has none: B_ii(home) / 0.2 s
    np.testing.assert_array_equal(derived.safe_damping,
                                  np.diag(panda.mass_matrix(panda.home)) / 0.2)
    assert np.all(derived.safe_damping > 0.0)
    with pytest.raises(ParameterValueError, match='initial_positions must have 7 values'):
        for_robot(simulator_settings({'initial_positions': [0.0, -0.15, 0.0],
                                      'safe_damping': [1.0]}), panda)


def test_joint_gains_take_one_value_for_every_joint_or_one_per_joint(panda):
    law = JointPDGravity(panda, [5.0], [1.0], q_desired=[0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0])
    assert law.kp.tolist() == [5.0] * 7 and law.kd.tolist() == [1.0] * 7
    law = JointPDGravity(panda, list(range(7)), [1.0] * 7)
    assert law.kp.tolist() == [float(i) for i in range(7)]
    with pytest.raises(ParameterValueError, match=f'kp must have 7 values \\(one per joint of '
                       f'panda: {PANDA_JOINTS}\\) or 1 \\(for every joint\\), got 6'):
        JointPDGravity(panda, [1.0] * 6, [1.0])
    with pytest.raises(ParameterValueError, match='kd must be >= 0.0'):
        JointPDGravity(panda, [1.0], [-1.0])


class _TaskProbe(ControlLaw):
    """A task-space test law: its target is a 3-D point whatever the arm."""

    name = 'task_probe'
    space = TASK
    parameters = ('kp', 'kd', 'x_desired')

    def __init__(self, robot, kp, kd, x_desired) -> None:
        super().__init__(robot)

    def compute(self, m):
        return LawOutput([0.0] * self.robot.n, [0.0] * 3, [0.0] * 3, [0.0] * 3)


class _NeedsSix(JointPDGravity):
    name = 'needs_six'

    @classmethod
    def unsupported(cls, robot):
        return None if robot.n >= 6 else 'this test law needs at least 6 joints'


def test_a_task_target_stays_3d_on_a_7_joint_arm():
    laws = {**LAWS, 'task_probe': _TaskProbe}
    values, s = cs.resolve({'controller': 'task_probe', 'robot_description_file': PANDA}, laws)
    assert s['target'].tolist() == values['x_desired'] and len(s['target']) == 3
    with pytest.raises(ParameterValueError, match='x_desired must have 3 values, got 7'):
        cs.resolve({'controller': 'task_probe', 'robot_description_file': PANDA,
                    'x_desired': [0.1] * 7}, laws)


def test_a_law_that_cannot_run_on_the_arm_is_refused_at_start_with_its_reason():
    laws = {**LAWS, 'needs_six': _NeedsSix}
    with pytest.raises(ParameterValueError, match='controller: needs_six cannot run on rrp3 '
                       '\\(3 joints: joint1, joint2, joint3\\): this test law needs at least 6 '
                       'joints'):
        cs.resolve({'controller': 'needs_six'}, laws)
    _, s = cs.resolve({'controller': 'needs_six', 'robot_description_file': PANDA, 'kp': [1.0],
                       'kd': [1.0], 'q_desired': [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0]}, laws)
    assert s['robot'].n == 7


def _params(tmp_path, sim: dict, ctl: dict = None) -> str:
    f = tmp_path / 'p.yaml'
    f.write_text(yaml.safe_dump({'simulator': {'ros__parameters': sim},
                                 **({'controller': {'ros__parameters': ctl}} if ctl else {})}))
    return str(f)


def test_the_launch_gives_robot_state_publisher_the_nodes_urdf(tmp_path):
    # A .urdf: its own text, also the nodes' robot_description.
    f = _params(tmp_path, {'robot_description_file': PANDA, 'mode': 'lockstep'})
    robot = robot_parameters(f)
    assert robot == {'robot_description_file': PANDA}
    text = resolve_robot_path(PANDA).read_text()
    assert robot_urdf(robot) == (text, True)
    assert urdf_parameters(robot) == {'robot_description': text}
    assert viewer_parameters(f) == {'robot_description_file': PANDA}
    # A robot YAML (or none: the packaged one): the URDF generated from it; not passed to the nodes.
    puma = _params(tmp_path, {'robot_description_file': PUMA, 'check_inertia': False})
    urdf, given = robot_urdf(robot_parameters(puma))
    assert not given and urdf == generate_urdf(load_params(resolve_robot_path(PUMA),
                                                           check_inertia=False))
    assert urdf_parameters(robot_parameters(puma)) == {}
    from rrp3_description.paths import packaged_robot_yaml
    assert robot_urdf({}) == (generate_urdf(load_params(packaged_robot_yaml())), False)
    # The controller's own section wins for its model.
    both = _params(tmp_path, {'robot_description_file': PANDA}, {'robot_description_file': ''})
    assert robot_parameters(both, 'controller') == {'robot_description_file': ''}
    with pytest.raises(LaunchArgumentError, match='robot_description_file:=/nowhere.urdf'):
        robot_urdf({'robot_description_file': '/nowhere.urdf'})


def test_a_sweep_on_another_arm_sets_its_joints_and_finds_its_robot(tmp_path):
    from rrp3_sim.sweep import _saturated
    from rrp3_sim.sweepfile import load_sweep
    p = tmp_path / 'sweep.yaml'
    p.write_text(yaml.safe_dump({'scenario': str(ARMS / 'two_link_joint_pd_gravity.yaml'),
                                 'grid': {'controller.kp': [30.0, 50.0],
                                          'simulator.initial_positions.1': [0.5]}}))
    sweep = load_sweep(p)
    runs = sweep.runs()
    assert len(runs) == 2
    for run, kp in zip(runs, (30.0, 50.0)):
        f = tmp_path / f'{run.run}.yaml'        # elsewhere than the base: its robot still found
        f.write_text(sweep.scenario_text(run))
        sc = load_scenario(f)
        assert sc.controller['kp'] == [kp]              # a number for a list: every element
        assert sc.simulator['initial_positions'] == [0.0, 0.5]    # joint 2 of the home
        assert sc.simulator['robot_description_file'] == str((ARMS / 'two_link.yaml').resolve())
    # The sweep's saturation check reads the simulated robot's limits (the Puma needs check_inertia).
    puma = load_scenario(ARMS / 'puma560_joint_inverse_dynamics.yaml')
    limit = load_robot(PUMA, check_inertia=False).effort_limit.tolist()
    assert _saturated({'peak_effort': limit}, puma)
    assert not _saturated({'peak_effort': [0.5 * x for x in limit]}, puma)


def test_the_wall_pushes_on_the_tip_of_a_2_joint_arm(tmp_path):
    """Contact at the tip for any arm: the 2-joint arm pressed into a wall under
    joint PD + gravity comes to rest where the PD torque balances J_Pᵀ f, with
    f the wall's spring force at the tip's depth (an independent computation
    from the model's forward kinematics and Jacobian)."""
    doc = yaml.safe_load((ARMS / 'two_link_joint_pd_gravity.yaml').read_text())
    doc['robot']['description_file'] = str((ARMS / 'two_link.yaml').resolve())
    doc['duration'] = 3.0
    doc['simulator']['wall'] = {'enabled': True, 'point': [0.0, 0.0, 0.1],
                                'normal': [0.0, 0.0, 1.0], 'stiffness': 2000.0}
    doc['controller']['q_desired'] = [-0.6, -0.8]        # behind the wall
    p = tmp_path / 'wall.yaml'
    p.write_text(yaml.safe_dump(doc))
    sc = load_scenario(p)
    run = fast.simulate(sc)
    assert run.diverged is None
    last = run.states[-1]
    robot = load_robot(ARMS / 'two_link.yaml')
    q = np.array(last.position)
    x = robot.ee_position(q)
    np.testing.assert_allclose(last.ee_position, x, atol=1e-12)
    depth = 0.1 - x[2]
    assert depth > 1e-3                                   # pressed into the wall
    np.testing.assert_allclose(last.force, [0.0, 0.0, 2000.0 * depth], rtol=1e-3, atol=1e-6)
    J = robot.jacobian(q)[:3]
    residual = 50.0 * (np.array(sc.controller['q_desired']) - q) + J.T @ np.array(last.force)
    assert np.abs(residual).max() < 1e-2 * 50.0 * np.abs(np.array(sc.controller['q_desired']) - q).max()


def test_the_viewer_draws_any_arm_it_is_given():
    from rrp3_sim.frames import UrdfFrames
    from rrp3_sim.settings import viewer_settings
    for given, n in (({'robot_description_file': PANDA}, 7),
                     ({'robot_description_file': PUMA, 'check_inertia': False}, 6),
                     ({'robot_description': resolve_robot_path(PANDA).read_text()}, 7)):
        robot = viewer_settings(given)['robot']
        frames = UrdfFrames(robot)
        assert frames.joint_names == robot.joint_names and robot.n == n
        moving = [t for t in frames.transforms(robot.home)]
        assert len(moving) == len(frames.joints) >= n
        np.testing.assert_allclose(frames.skeleton(robot.home)[-1], robot.ee_position(robot.home),
                                   atol=1e-12)
    with pytest.raises(ParameterValueError, match='robot_description_file: .*check_inertia=False'):
        viewer_settings({'robot_description_file': PUMA})
