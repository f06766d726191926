"""The arm in motion (analysis/animation.py): from a short real run's bag, read back.

What is drawn is checked on the drawing's data (the artists' coordinates) and
against the bag's own /ee_pose; the GIF is decoded with Pillow.
"""
import copy

import numpy as np
import pytest
import yaml
from PIL import Image

from rrp3_description import load_robot
from rrp3_sim import fast
from rrp3_sim.analysis import animation as anim
from rrp3_sim.analysis.series import controller_state, joint_states, wrench
from rrp3_sim.bag import read_bag
from rrp3_sim.scenario import load_scenario, shipped_scenarios
from scenarios import with_duration

#: The bound the README states for one run's arm.gif.
MAX_BYTES = 400_000




def _frames_of_gif(path):
    im = Image.open(path)
    out = []
    for k in range(im.n_frames):
        im.seek(k)
        out.append(np.asarray(im.convert('RGB'), dtype=np.int16))
    return out


@pytest.fixture(scope='module')
def wall_run(tmp_path_factory):
    """11_parallel_force_position for 0.6 s: it moves, touches the wall, pushes."""
    tmp = tmp_path_factory.mktemp('anim')
    sc = with_duration(tmp, '11_parallel_force_position', 0.6)
    out = tmp / 'run'
    m = fast.run(sc, out, write_bag=True, figures=True)
    return sc, out, m


def test_the_run_has_an_animation_of_several_differing_frames_within_the_bound(wall_run):
    sc, out, m = wall_run
    assert m['status'] == 'ok' and m['figures'][0] == 'arm.gif'
    gif = out / 'figures' / 'arm.gif'
    assert gif.read_bytes()[:6] == b'GIF89a'
    assert 10_000 < gif.stat().st_size <= MAX_BYTES
    frames = _frames_of_gif(gif)
    assert len(frames) == anim.FRAMES
    different = sum(np.any(a != b) for a, b in zip(frames, frames[1:]))
    assert different == len(frames) - 1          # every frame shows a new state
    assert np.abs(frames[0] - frames[-1]).mean() > 0.5
    im = Image.open(gif)
    assert im.info['loop'] == 0 and im.info['duration'] == int(round(1000 / anim.FPS))


def test_the_first_frame_is_the_runs_first_state_and_the_drawing_shows_the_data(wall_run):
    sc, out, m = wall_run
    bag = read_bag(out / 'bag')
    js, cs, w = joint_states(bag), controller_state(bag), wrench(bag)
    robot = load_robot()
    a = anim.arm_frames(robot, js.t, js['q'], reference=(cs.t, cs['reference'], 'task'),
                        force=(w.t, w['force']), wall=anim.wall_of(sc))
    # The first frame is the arm at the scenario's initial positions, and its last chain
    # point the end-effector the simulator published first (an independent FK).
    assert a.t[0] == js.t[0] == 0.0
    q0 = np.asarray(sc.simulator['initial_positions'] or robot.home)      # [] = the home
    np.testing.assert_allclose(js['q'][0], q0)
    expected = np.array([T[:3, 3] for T in robot.frames(q0)])
    np.testing.assert_allclose(a.chain[0], expected, atol=1e-12)
    p0 = bag.topics['/ee_pose'][0][1].pose.position
    np.testing.assert_allclose(a.chain[0, -1], [p0.x, p0.y, p0.z], atol=1e-12)
    assert a.chain.shape == (anim.FRAMES, robot.n + 3, 3)
    # The arm moves, the reference and the force come from the bag, the wall from the scenario.
    assert np.ptp(a.chain[:, -1], axis=0).max() > 0.01
    np.testing.assert_allclose(a.target, cs['reference'][-1])
    k = len(a.t) - 1
    np.testing.assert_allclose(a.force[k], w['force'][np.searchsorted(w.t, a.t[k])])
    assert np.linalg.norm(a.force[-1]) > 1.0
    np.testing.assert_allclose(a.wall.point, sc.simulator['wall.point'])
    # What the drawing draws for frame 0 and the last frame: the arm's chain in each view,
    # the force arrow at the end-effector. The GIF's frames are these drawings.
    drawing = anim.ArmDrawing(a, sc.name)
    try:
        assert drawing.views == [(0, 1), (1, 2)]       # top; the wall (normal y) edge-on
        gif = _frames_of_gif(out / 'figures' / 'arm.gif')
        for k in (0, len(a.t) - 1):
            drawing.show(k)
            for v, (h, u) in enumerate(drawing.views):
                x, y = drawing.arm[v].get_data()
                np.testing.assert_allclose(x, a.chain[k, :, h])
                np.testing.assert_allclose(y, a.chain[k, :, u])
                np.testing.assert_allclose(drawing.force[v].get_offsets()[0],
                                           a.chain[k, -1, [h, u]])
                np.testing.assert_allclose(drawing.force[v].U[0],
                                           a.force[k, h] * drawing.force_scale)
            rgb = drawing.rgb().astype(np.int16)
            assert rgb.shape == gif[k].shape
            assert np.abs(rgb - gif[k]).mean() < 3.0        # the palette's rounding only
        assert 'N' in drawing.text.get_text() and 't = ' in drawing.text.get_text()
    finally:
        drawing.close()


@pytest.mark.parametrize('joints', [2, 4])
def test_any_number_of_joints(tmp_path, joints):
    """Written against Robot.frames: an arm of 2 or 4 joints draws its n + 3 chain points."""
    doc = yaml.safe_load(open(load_robot().params.source))
    doc.pop('home'), doc.pop('hold_damping')     # the packaged arm's: 3 values each
    while len(doc['joints']) < joints:
        j = copy.deepcopy(doc['joints'][-1])
        j['name'] = f'joint{len(doc["joints"]) + 1}'
        j['link']['name'] = f'link{len(doc["joints"]) + 1}'
        doc['joints'].append(j)
    doc['joints'] = doc['joints'][:joints]
    (tmp_path / 'arm.yaml').write_text(yaml.safe_dump(doc))
    robot = load_robot(tmp_path / 'arm.yaml')
    t = np.linspace(0.0, 1.0, 201)
    q = robot.lower + (robot.upper - robot.lower) * (0.5 + 0.3 * np.sin(
        2 * np.pi * t[:, None] * (1 + np.arange(joints))))
    a = anim.arm_frames(robot, t, q, reference=(t, q[::-1], 'joint'), frames=12)
    assert a.chain.shape == a.reference_chain.shape == (12, joints + 3, 3)
    np.testing.assert_allclose(a.chain[0], [T[:3, 3] for T in robot.frames(q[0])], atol=1e-12)
    path = anim.write_gif(tmp_path / 'arm.gif', a, f'{joints} joints')
    frames = _frames_of_gif(path)
    assert len(frames) == 12 and np.any(frames[0] != frames[6])


def test_bad_input_is_refused_by_name():
    robot = load_robot()
    with pytest.raises(ValueError, match=r'expected q of shape \(5, 3\)'):
        anim.arm_frames(robot, np.arange(5.0), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="space must be 'joint' or 'task'"):
        anim.arm_frames(robot, np.arange(5.0), np.zeros((5, 3)),
                        reference=(np.arange(5.0), np.zeros((5, 3)), 'wrist'))
    with pytest.raises(ValueError, match='frames must be at least 2'):
        anim.arm_frames(robot, np.arange(5.0), np.zeros((5, 3)), frames=1)


def test_no_wall_and_views():
    sc = load_scenario(next(p for p in shipped_scenarios() if p.stem == '01_joint_pd_gravity'))
    assert anim.wall_of(sc) is None
    robot = load_robot()
    t = np.linspace(0, 1, 11)
    q = np.zeros((11, 3))
    q[:, 0] = np.linspace(0.0, 0.5, 11)       # joint 1 swings the arm about z
    a = anim.arm_frames(robot, t, q, frames=11)
    h, v = anim.views(a)[1]
    assert v == 2 and h in (0, 1)
    assert [anim._round_up(x) for x in (0.7, 1.0, 1.5, 3.0, 7.0, 42.0)] == [1, 1, 2, 5, 10, 50]


def test_the_png_panels_follow_the_number_of_joints(tmp_path):
    from rrp3_sim.analysis import figures
    t = np.linspace(0.0, 1.0, 50)
    sizes = {}
    for n in (3, 4):
        q = np.sin(t[:, None] * np.arange(1, n + 1))
        p = figures.joints(tmp_path / f'j{n}.png', f'{n} joints', t, q, (t, q + 0.1))
        figures.errors(tmp_path / f'e{n}.png', f'{n} joints', t, q, False)
        sizes[n] = Image.open(p).size
    assert sizes[3] == (720, 648) and sizes[4] == (720, 864)     # 2.4 in per panel at 90 dpi
