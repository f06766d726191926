"""n joints over ROS (issue 22's done-when tests): on the 7-joint Panda (the
packaged URDF), its shipped scenarios run by `experiment` as three processes
(simulator, controller, recorder) over Fast DDS: joint PD + gravity reaches
its target within 1e-3 rad; operational PD + gravity reaches its 3-D point
within 1e-3 m (the tip's position from the model's forward kinematics of the
last joint state) with no joint at a stop at any step; and each fast-mode twin
writes the same bag, message for message, floats bit for bit (read back with
the mcap library, as test_parity does). Also: the nodes refuse a per-joint
parameter of the wrong length at start, naming the robot and its joints."""
import json
import subprocess

import numpy as np
import pytest
import yaml
from test_parity import read_with_mcap

from rrp3_description import load_robot
from rrp3_sim import fast
from rrp3_sim.processes import executable
from rrp3_sim.scenario import find_scenario, load_scenario

PANDA = 'package://rrp3_description/urdf/panda.urdf'
#: A joint closer than this to a stop at any step counts as hitting it [rad].
STOP_MARGIN = 1e-3


def _positions(states) -> np.ndarray:
    """(N, n) joint positions of a bag's /joint_states (floats as their hex bits)."""
    return np.array([[float.fromhex(x) for x in dict(m)['position']] for _, m in states])


@pytest.mark.timeout(360)
@pytest.mark.parametrize('name', ['panda_joint_pd_gravity', 'panda_operational_pd_gravity'])
def test_panda_over_ros_reaches_its_target_without_a_stop_and_equals_fast_mode(name, ros,
                                                                               tmp_path):
    path = find_scenario(name)
    sc = load_scenario(path)
    robot = load_robot(PANDA, tip_link=sc.controller['tip_link'] or None)
    out = tmp_path / 'ros'
    r = subprocess.run([executable('experiment'), str(path), '--out', str(out), '--no-figures'],
                       env=ros.env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    bag = read_with_mcap(out / 'bag')
    states = bag['/joint_states']
    steps = round(sc.duration * 1000)
    assert len(states) == steps + 1
    assert list(dict(states[-1][1])['name']) == [f'panda_joint{i}' for i in range(1, 8)]
    q = _positions(states)
    assert q.shape == (steps + 1, 7)
    inside = (q > robot.lower + STOP_MARGIN) & (q < robot.upper - STOP_MARGIN)
    assert inside.all(), ('a joint at a stop', np.argwhere(~inside)[:5].tolist())
    if sc.law == 'joint_pd_gravity':
        np.testing.assert_allclose(q[-1], sc.controller['q_desired'], atol=1e-3, rtol=0)
    else:
        x = robot.ee_position(q[-1])
        assert np.max(np.abs(x - np.asarray(sc.controller['x_desired']))) < 1e-3, x.tolist()
    effort = dict(bag['/effort_controller/commands'][-1][1])['data']
    assert len(effort) == 7
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['status'] == 'ok'
    # The same scenario in fast mode: the same bag, bit for bit.
    m = fast.run(sc, tmp_path / 'fast', figures=False)
    assert m['status'] == 'ok'
    ours = read_with_mcap(tmp_path / 'fast' / 'bag')
    assert set(ours) == set(bag)
    for topic in sorted(bag):
        a, b = bag[topic], ours[topic]
        assert len(a) == len(b), topic
        diff = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
        assert diff is None, (topic, diff, a[diff], b[diff])
    meta = [yaml.safe_load((d / 'bag' / 'metadata.yaml').read_text())
            for d in (out, tmp_path / 'fast')]
    counts = [{t['topic_metadata']['name']: t['message_count']
               for t in side['rosbag2_bagfile_information']['topics_with_message_count']}
              for side in meta]
    assert counts[0] == counts[1]


@pytest.mark.timeout(120)
def test_the_nodes_refuse_a_per_joint_parameter_of_the_wrong_length_at_start(ros):
    joints = ', '.join(f'panda_joint{i}' for i in range(1, 8))
    for exe, params, words in (
            ('simulator', {'robot_description_file': PANDA, 'safe_damping': [1.0],
                           'initial_positions': [0.0, -0.15, 0.0]},
             [f'initial_positions must have 7 values (one per joint of panda: {joints}), got 3']),
            ('simulator', {'robot_description_file': PANDA, 'safe_damping': [1.0, 2.0]},
             [f'safe_damping must have 7 values (one per joint of panda: {joints}) or 1 (for '
              'every joint), got 2']),
            ('controller', {'robot_description_file': PANDA, 'kp': [1.0, 2.0],
                            'q_desired': [0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0]},
             [f'kp must have 7 values (one per joint of panda: {joints}) or 1 (for every '
              'joint), got 2']),
            ('controller', {'robot_description_file': PANDA},
             ['q_desired must have 7 values', "3 values are the report arm's default: give "
              'q_desired for this arm'])):
        child = ros.start(f'bad_{exe}', exe, params=params)
        child.proc.wait(timeout=60)
        text = child.output()
        assert child.proc.returncode == 2, text
        assert all(w in text for w in words), text


@pytest.mark.timeout(120)
def test_the_printed_defaults_with_an_empty_initial_positions_start_the_simulator(ros, tmp_path):
    """`simulator --print-params` writes initial_positions: [] (the robot's
    home); ROS 2 cannot type that empty list, and the node takes it as the
    default it is: a params file of the defaults starts the simulator."""
    r = subprocess.run([executable('simulator'), '--print-params'], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert yaml.safe_load(r.stdout)['/**']['ros__parameters']['initial_positions'] == []
    doc = yaml.safe_load(r.stdout)
    doc['/**']['ros__parameters'].update(end_time=0.05, expected_subscribers=[''])
    f = tmp_path / 'defaults.yaml'
    f.write_text(yaml.safe_dump(doc))
    assert 'initial_positions: []' in f.read_text()
    child = ros.start('sim', 'simulator', '--params-file', str(f))
    child.proc.wait(timeout=60)
    text = child.output()
    assert child.proc.returncode == 0, text
    assert 'q0 = [0.0, -0.15, 0.0]' in text, text           # the report arm's home
