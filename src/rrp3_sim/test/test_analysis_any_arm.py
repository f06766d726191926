"""The analysis (metrics, theory, figures, animation, the report's tables) of
arms other than the report's: a planar 2R (2 revolute joints, a task on the
x-z plane's two axes) and the Panda (7 joints).

No node or law is needed: each test runs a short pure simulation
(`rrp3_sim.plant.Plant`, the simulator's integrator) with a control law
written inline, writes the run as the recorder would (`rrp3_sim.bag`'s
BagWriter: /joint_states, /controller/state with arrays of the arm's size,
/ft_sensor/wrench), and analyses that bag with a scenario whose robot is the
arm. The theory's numbers are checked against closed forms computed here.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from PIL import Image

from rrp3_description import load_robot
from rrp3_sim.analysis import sections
from rrp3_sim.analysis.report import analyze_run
from rrp3_sim.analysis.spaces import TaskAxes, parse_axes, task_axes
from rrp3_sim.bag import BagWriter, typestore
from rrp3_sim.plant import Plant
from rrp3_sim.scenario import load_scenario, shipped_scenarios
from rrp3_sim.wall import Wall

PLANAR = 'package://rrp3_description/config/planar2r.yaml'
PANDA = 'package://rrp3_description/urdf/panda.urdf'
READY = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
H = 1e-3


def _scenario(tmp_path, robot_file, tip, law, duration, simulator=None, controller=None):
    """A scenario of another arm: a shipped one's resolved parameters, its robot,
    law and values replaced (the loader's robot: key comes with the n-joint branch)."""
    base = load_scenario(next(p for p in shipped_scenarios() if p.stem == '01_joint_pd_gravity'))
    robot = {'robot_description_file': robot_file, 'tip_link': tip, 'robot_description': ''}
    return dataclasses.replace(
        base, path=tmp_path / f'{law}.yaml', name=f'test_{law}', description='', duration=duration,
        simulator={**base.simulator, **robot, **(simulator or {})},
        controller={**base.controller, **robot, 'controller': law, **(controller or {})})


def _write_bag(path, robot, law, space, rows, forces=None):
    """The run as the recorder writes it. rows: (t, q, qd, effort, reference,
    measurement), one per step; forces: the environment's force per step."""
    ts = typestore()
    T = ts.types
    Time, Header, Vector3 = (T['builtin_interfaces/msg/Time'], T['std_msgs/msg/Header'],
                             T['geometry_msgs/msg/Vector3'])
    zero = Vector3(0.0, 0.0, 0.0)
    w = BagWriter(path)
    topics = {'/joint_states': 'sensor_msgs/msg/JointState',
              '/controller/state': 'rrp3_msgs/msg/ControllerState'}
    if forces is not None:
        topics['/ft_sensor/wrench'] = 'geometry_msgs/msg/WrenchStamped'
    for name, typename in topics.items():
        w.add_topic(name, typename)
    for k, (t, q, qd, u, ref, meas) in enumerate(rows):
        t_ns = int(round(t * 1e9))
        header = Header(Time(t_ns // 1_000_000_000, t_ns % 1_000_000_000), 'base_link')
        js = T['sensor_msgs/msg/JointState'](header, list(robot.joint_names), np.array(q),
                                             np.array(qd), np.array(u))
        w.write('/joint_states', t_ns, ts.serialize_cdr(js, topics['/joint_states']))
        cs = T['rrp3_msgs/msg/ControllerState'](
            header=header, controller=law, space=space, reference=np.array(ref),
            measurement=np.array(meas), error=np.array(ref) - np.array(meas), effort=np.array(u),
            force_valid=False, force_desired=zero, force_measured=zero,
            parameter_estimate=np.zeros(0))
        w.write('/controller/state', t_ns, ts.serialize_cdr(cs, topics['/controller/state']))
        if forces is not None:
            f = forces[k]
            msg = T['geometry_msgs/msg/WrenchStamped'](
                header, T['geometry_msgs/msg/Wrench'](Vector3(*f), zero))
            w.write('/ft_sensor/wrench', t_ns, ts.serialize_cdr(msg, topics['/ft_sensor/wrench']))
    w.close()


def _run(robot, q0, law_fn, steps, wall=None):
    """Plant steps under law_fn(q, qd) -> (effort, reference, measurement); the rows
    and the contact forces (state k, the effort applied from it: saturated at the
    effort limits, as the simulator reports it)."""
    plant = Plant(robot, wall=wall, q0=q0)
    rows, forces = [], []
    for _ in range(steps):
        q, qd = plant.q.copy(), plant.qd.copy()
        u, ref, meas = law_fn(q, qd)
        u = plant.saturate(u)
        rows.append((plant.t, q, qd, u, ref, meas))
        forces.append(plant.contact_force.copy())
        plant.step(u)
    return rows, forces


def _png_height(path):
    with Image.open(path) as im:
        return im.size[1]


def test_task_axes_and_units():
    assert parse_axes('xz') == (0, 2) and task_axes({'task_axes': 'xz'}, 2) == TaskAxes((0, 2))
    assert task_axes({}, 3) == TaskAxes((0, 1, 2)) and task_axes(None, 6) == TaskAxes((0, 1, 2), 3)
    assert task_axes({'task_axes': 'xz'}, 5) == TaskAxes((0, 2), 3)     # with orientation
    assert task_axes({'task_axes': 'xz'}, 3) == TaskAxes((0, 1, 2))     # the whole point
    assert TaskAxes((0, 2)).labels('e_') == ['e_x [m]', 'e_z [m]']
    np.testing.assert_allclose(TaskAxes((0, 2)).point([[1.0, 2.0]], [[7.0, 8.0, 9.0]]),
                               [[1.0, 8.0, 2.0]])
    for bad in ('xx', 'w', ''):
        with pytest.raises(ValueError, match='task_axes: expected some of x, y, z'):
            parse_axes(bad)


def test_planar_arm_passive_compliance_on_two_task_axes(tmp_path):
    """The 2R presses into a wall at x = 1.3 m under passive compliance on (x, z):
    the equilibrium and the contact force are theory's (K_P + K n n^T) x_e =
    K_P x_d + K n n^T x_r, the figures and tables have 2 joints and 2 task axes."""
    robot = load_robot(PLANAR)
    kp, kd = np.array([2000.0, 2000.0]), np.array([1500.0, 1500.0])
    x_d, x_r, K = np.array([1.4, 0.0, 0.3]), 1.3, 5000.0
    ax = [0, 2]

    def law(q, qd):
        J = robot.jacobian(q)[ax]
        x = robot.ee_position(q)[ax]
        u = J.T @ (kp * (x_d[ax] - x) - kd * (J @ qd)) + robot.gravity(q)
        return u, x_d[ax], x
    q0 = [-np.pi / 4, 3 * np.pi / 4]
    wall = Wall((x_r, 0.0, 0.0), (-1.0, 0.0, 0.0), K, 50.0)
    rows, forces = _run(robot, q0, law, 2500, wall)
    _write_bag(tmp_path / 'bag', robot, 'compliance', 1, rows, forces)
    sc = _scenario(tmp_path, PLANAR, '', 'compliance', 2.5,
                   {'initial_positions': q0, 'wall.enabled': True, 'wall.point': [x_r, 0.0, 0.0],
                    'wall.normal': [-1.0, 0.0, 0.0], 'wall.stiffness': K, 'wall.damping': 50.0},
                   {'compliance_mode': 'passive', 'task_axes': 'xz', 'x_desired': x_d.tolist(),
                    'kp': kp.tolist(), 'kd': kd.tolist()})
    m = analyze_run(tmp_path, sc)
    assert m['joints'] == {'names': ['joint1', 'joint2'], 'position_units': ['rad', 'rad'],
                           'effort_units': ['N m', 'N m'], 'effort_limits': [2500.0, 1000.0]}
    assert m['space'] == 'task' and m['task_axes'] == 'xz' and m['error']['unit'] == 'm'
    assert len(m['error']['final']) == 2 and len(m['peak_effort']) == 2
    x_e = (kp[0] * x_d[0] + K * x_r) / (kp[0] + K)            # along the normal (x)
    (pos, force) = m['theory']
    np.testing.assert_allclose(pos['predicted'], [x_e, 0.3], atol=1e-6)   # metrics.json: 6 digits
    np.testing.assert_allclose(force['predicted'], [K * (x_r - x_e), 0.0, 0.0], atol=1e-6)
    assert all('(within tolerance)' in r['agreement'] for r in m['theory']), m['theory']
    assert {'arm.gif', 'joints.png', 'efforts.png', 'error.png', 'task.png', 'force.png'} \
        <= set(m['figures'])
    figs = tmp_path / 'figures'
    assert _png_height(figs / 'joints.png') == _png_height(figs / 'task.png') == int(2 * 2.4 * 90)
    table = sections.metrics_table(m)
    assert ('peak effort per joint [N m, N m]', sections.fmt(m['peak_effort'], 3)) in table.rows


def test_planar_arm_inverse_dynamics_step_settles_as_its_error_dynamics(tmp_path):
    """Joint inverse dynamics on the exact model after a set-point step: settling time
    and overshoot are those of e'' + K_D e' + K_P e = 0 (zeta 0.6: 9.48 %)."""
    robot = load_robot(PLANAR)
    q0 = np.array(robot.home)
    q_d = q0 + [0.3, -0.3]
    kp, kd = 25.0, 6.0

    def law(q, qd):
        return robot.inverse_dynamics(q, qd, kp * (q_d - q) - kd * qd), q_d, q
    rows, _ = _run(robot, q0, law, 3000)
    _write_bag(tmp_path / 'bag', robot, 'joint_inverse_dynamics', 0, rows)
    sc = _scenario(tmp_path, PLANAR, '', 'joint_inverse_dynamics', 3.0,
                   {'initial_positions': q0.tolist()},
                   {'q_desired': q_d.tolist(), 'kp': [kp, kp], 'kd': [kd, kd],
                    'trajectory_duration': 0.0})
    m = analyze_run(tmp_path, sc, animation=False)
    assert len(m['theory']) == 3, m['theory']
    assert m['theory'][0]['quantity'] == 'steady joint position [rad, rad] = q_desired'
    zeta = kd / (2 * np.sqrt(kp))
    overshoot = np.exp(-zeta * np.pi / np.sqrt(1 - zeta ** 2))
    assert m['theory'][2]['predicted'] == pytest.approx(overshoot, rel=1e-3)
    assert all('(within tolerance)' in r['agreement'] for r in m['theory']), m['theory']
    assert m['error']['unit'] == 'rad'


def test_seven_joint_arm_joint_pd_gravity(tmp_path):
    """The Panda under joint PD + gravity: ControllerState arrays of 7, seven panels
    labelled by its joint names, the steady position theory predicts (q_desired)."""
    robot = load_robot(PANDA, tip_link='panda_link8')
    kp = np.array([200.0, 200.0, 150.0, 150.0, 20.0, 20.0, 5.0])
    kd = np.array([20.0, 30.0, 20.0, 20.0, 2.0, 2.0, 0.5])
    q_d = np.array([0.2, -0.6, 0.1, -2.2, 0.1, 1.7, 0.9])

    def law(q, qd):
        return kp * (q_d - q) - kd * qd + robot.gravity(q), q_d, q
    rows, _ = _run(robot, READY, law, 2500)
    _write_bag(tmp_path / 'bag', robot, 'joint_pd_gravity', 0, rows)
    sc = _scenario(tmp_path, PANDA, 'panda_link8', 'joint_pd_gravity', 2.5,
                   {'initial_positions': READY},
                   {'q_desired': q_d.tolist(), 'kp': kp.tolist(), 'kd': kd.tolist()})
    m = analyze_run(tmp_path, sc)
    assert m['joints']['names'] == [f'panda_joint{i}' for i in range(1, 8)]
    assert m['joints']['effort_units'] == ['N m'] * 7 and len(m['error']['final']) == 7
    (row,) = m['theory']
    assert row['quantity'] == 'steady joint position [rad, rad, rad, rad, rad, rad, rad] = q_desired'
    assert '(within tolerance)' in row['agreement'], row
    assert _png_height(tmp_path / 'figures' / 'joints.png') == int(7 * 2.4 * 90)
    assert _png_height(tmp_path / 'figures' / 'efforts.png') == int(7 * 2.4 * 90)


def test_a_bag_of_another_arm_needs_its_robot(tmp_path):
    """Without the run's robot, a 2-joint bag is refused by name, not analysed as the RRP3."""
    from rrp3_sim.analysis import cli
    from rrp3_sim.bag import BagError
    from rrp3_sim.analysis.report import analyze_bag
    robot = load_robot(PLANAR)

    def law(q, qd):
        return robot.gravity(q), q, q
    rows, _ = _run(robot, robot.home, law, 20)
    _write_bag(tmp_path / 'bag', robot, 'joint_pd_gravity', 0, rows)
    with pytest.raises(BagError, match=r'/joint_states has 2 joints, the robot rrp3 3'):
        analyze_bag(tmp_path / 'bag', None)
    assert cli.main([str(tmp_path / 'bag'), '--no-figures', '--robot', PLANAR]) == 0
    assert cli.main([str(tmp_path / 'bag'), '--no-figures', '--robot', 'nowhere.yaml']) == 2


def test_the_other_arms_section_from_run_directories(tmp_path):
    """Run directories as the demo leaves them (metrics.json, scenario.yaml with its
    robot:, bag, figures): the section's summary puts each theory row beside the
    measurement with the arm and the law, one subsection per arm, each run's figures
    by paths relative to the report; a failed run shows its reason."""
    import yaml

    from rrp3_sim.analysis import document as doc
    from rrp3_sim.analysis import other_arms
    out = tmp_path / 'report'
    runs = []
    robot = load_robot(PLANAR)
    q0 = np.array(robot.home)
    q_d = q0 + [0.3, -0.3]
    for name, kp, kd in (('planar2r_joint_inverse_dynamics', 25.0, 6.0),
                         ('planar2r_joint_inverse_dynamics_soft', 16.0, 4.8)):
        run_dir = out / 'other_arms' / name

        def law(q, qd):
            return robot.inverse_dynamics(q, qd, kp * (q_d - q) - kd * qd), q_d, q
        rows, _ = _run(robot, q0, law, 2500)
        _write_bag(run_dir / 'bag', robot, 'joint_inverse_dynamics', 0, rows)
        (run_dir / 'scenario.yaml').write_text(yaml.safe_dump(
            {'name': name, 'robot': {'description_file': PLANAR}}))
        sc = _scenario(tmp_path, PLANAR, '', 'joint_inverse_dynamics', 2.5,
                       {'initial_positions': q0.tolist()},
                       {'q_desired': q_d.tolist(), 'kp': [kp, kp], 'kd': [kd, kd],
                        'trajectory_duration': 0.0})
        analyze_run(run_dir, dataclasses.replace(sc, name=name), animation=False)
        runs.append(other_arms.read_run(run_dir))
    runs.append(other_arms.failed_run('panda_joint_pd_gravity', out / 'other_arms' / 'x',
                                      PANDA, 'controller: a reason'))
    blocks = other_arms.section(runs, out, 18)
    assert blocks[0] == doc.Heading(1, 'Other arms')
    summary = blocks[2]
    assert len(summary.rows) == 3 + 3 + 1           # three theory rows per run, the failure
    first = runs[0].metrics['theory']
    for t, row in zip(first, summary.rows):
        assert row[:3] == ('`planar2r_joint_inverse_dynamics`', 'planar2r.yaml',
                           '`joint_inverse_dynamics`')
        assert row[3:7] == (t['quantity'], sections.fmt(t['predicted']),
                            sections.fmt(t['measured']), t['agreement'])
        assert row[9] == sections.fmt(max(np.array(runs[0].metrics['peak_effort'])
                                          / robot.effort_limit), 3)
    assert summary.rows[-1][0] == '`panda_joint_pd_gravity`' and 'controller: a reason' in \
        summary.rows[-1][3]
    headings = [b.text for b in blocks if isinstance(b, doc.Heading)]
    assert '18.1 planar2r.yaml' in headings and '18.2 panda.urdf' in headings
    md = doc.markdown(blocks)
    assert '`joint1` [rad], `joint2` [rad]' in md
    images = [i for b in blocks if isinstance(b, doc.Images) for i in b.images]
    assert len(images) == 2 * 3 and all((out / i.src).is_file() for i in images)
    assert 'OUTSIDE' not in md and '(within tolerance)' in md
    assert '<table>' in doc.html(blocks, 'x')


@pytest.mark.parametrize('kp, kd', [(25.0, 6.0), (25.0, 10.0), (25.0, 16.0)])
def test_error_dynamics_closed_form_matches_an_integration(kp, kd):
    """e'' + kd e' + kp e = 0 from (e0, 0): under-, critically and over-damped."""
    from rrp3_sim.analysis.theory import error_dynamics
    t = np.arange(0.0, 2.0, 1e-3)
    e0 = np.array([0.3, -0.2])
    closed = error_dynamics(t, e0, kp, kd)
    x, v, out = e0.copy(), np.zeros(2), []
    f = lambda x, v: (v, -kd * v - kp * x)       # noqa: E731
    for _ in t:
        out.append(x.copy())
        k1 = f(x, v)
        k2 = f(x + 5e-4 * k1[0], v + 5e-4 * k1[1])
        k3 = f(x + 5e-4 * k2[0], v + 5e-4 * k2[1])
        k4 = f(x + 1e-3 * k3[0], v + 1e-3 * k3[1])
        x = x + 1e-3 / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + 1e-3 / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    np.testing.assert_allclose(closed, np.array(out), atol=1e-10)


def test_the_animation_places_a_task_reference_of_k_components_on_its_axes():
    """A planar task's (x, z) reference is drawn in the arm's plane at the measured
    end-effector's y; a 6-D task's first three components are its point."""
    from rrp3_sim.analysis import animation as anim
    robot = load_robot(PLANAR)
    t = np.linspace(0.0, 1.0, 11)
    q = robot.home + np.outer(t, [0.2, -0.1])
    ref = np.column_stack([1.0 + t, 0.5 - t])                  # (x, z)
    a = anim.arm_frames(robot, t, q, reference=(t, ref, 'task'), task_axes=TaskAxes((0, 2)),
                        frames=11)
    ee = np.array([robot.ee_position(x) for x in q])
    np.testing.assert_allclose(a.reference, np.column_stack([ref[:, 0], ee[:, 1], ref[:, 1]]))
    np.testing.assert_allclose(a.target, [2.0, ee[-1, 1], -0.5])
    six = np.column_stack([1.0 + t, 2.0 * t, 0.5 - t, np.zeros((11, 3))])
    b = anim.arm_frames(robot, t, q, reference=(t, six, 'task'), frames=11)
    np.testing.assert_allclose(b.reference, six[:, :3])


def test_planar_theory_reads_a_task_state_of_two_or_three_components(tmp_path):
    """x_desired on (x, z) beside the state's x and z, whether the law reports the
    task's two components or the whole point."""
    from rrp3_sim.analysis.series import Series
    from rrp3_sim.analysis.theory import predict
    robot = load_robot(PLANAR)
    sc = _scenario(tmp_path, PLANAR, '', 'operational_pd_gravity', 1.0,
                   {'initial_positions': list(robot.home)},
                   {'task_axes': 'xz', 'x_desired': [1.1, 0.0, 0.6]})
    pred = predict(sc, robot)
    for meas in ([1.1, 0.6], [1.1, 0.3, 0.6]):
        (row,) = pred.compare({}, Series(np.zeros(1), {'measurement': np.array([meas])}), None)
        assert row['predicted'] == row['measured'] == [1.1, 0.6], row
        assert row['quantity'] == 'steady end-effector position on x, z [m] = x_desired'
