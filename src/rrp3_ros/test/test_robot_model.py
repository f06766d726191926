"""The robot a node's parameters name: robot_description (URDF text) wins over
robot_description_file; tip_link picks the chain's end; errors name the parameter."""
import pytest

from rrp3_description import load_robot
from rrp3_description.paths import packaged_robot_yaml
from rrp3_ros.validation import ParameterValueError, robot_model, robot_of

from rrp3_description.urdf import generate_urdf


def test_the_urdf_text_wins_over_the_file_and_tip_link_ends_the_chain():
    xml = generate_urdf(load_robot().params)
    robot = robot_model(str(packaged_robot_yaml()), 0.0, xml, 'ee_link')   # its DH frames are leaves too
    assert robot.params.source != str(packaged_robot_yaml()) and robot.n == 3
    short = robot_of({'robot_description_file': '', 'robot_description': xml, 'tip_link': 'link2'})
    assert short.n == 2 and short.joint_names == ('joint1', 'joint2')


def test_bad_robot_parameters_are_refused_naming_the_parameter():
    with pytest.raises(ParameterValueError, match=r'^robot_description: .*not well-formed|^robot_description: '):
        robot_model('', 0.0, '<robot name="x"><link', '')
    with pytest.raises(ParameterValueError, match=r'^robot_description_file: .*tip_link'):
        robot_model('', 0.0, '', 'link2')          # a robot YAML is one chain already
    with pytest.raises(ParameterValueError, match=r"^robot_description: .*'nope'"):
        robot_model('', 0.0, generate_urdf(load_robot().params), 'nope')


def test_the_rest_pose_comes_from_robot_yaml_or_is_the_middle_of_each_range():
    assert load_robot().home.tolist() == [0.0, -0.15, 0.0]
    xml = generate_urdf(load_robot().params)       # no home in a URDF: mid-range
    assert robot_model('', 0.0, xml, 'ee_link').home.tolist() == [0.0, -0.15, 0.0]
    panda = robot_model('package://rrp3_description/urdf/panda.urdf', 0.0)
    assert panda.home.tolist() == (0.5 * (panda.lower + panda.upper)).tolist()
    assert panda.home[3] < -1.5 and panda.home[5] > 1.8      # the elbow and the wrist: off 0


def test_a_shipped_robot_is_named_by_its_package_uri():
    panda = robot_model('package://rrp3_description/urdf/panda.urdf', 0.0)
    assert panda.n == 7 and panda.joint_names[0] == 'panda_joint1'
    with pytest.raises(ParameterValueError, match=r'^robot_description_file: .*nothere.urdf'):
        robot_model('package://rrp3_description/urdf/nothere.urdf', 0.0)


@pytest.mark.parametrize('key, value, words', [
    ('home', [0.0, -0.15], 'home: expected a list of 3 numbers (one per joint)'),
    ('home', [0.0, 0.5, 0.0], 'home[1]: expected a position of joint2 inside [-0.3, 0]'),
    ('hold_damping', [1.0], 'hold_damping: expected a list of 3 numbers (one per joint)'),
    ('hold_damping', [1.0, -2.0, 0.5], 'hold_damping[1]: expected a damping >= 0')])
def test_a_bad_rest_pose_or_hold_damping_is_refused_naming_the_key(key, value, words, tmp_path):
    import yaml
    doc = yaml.safe_load(packaged_robot_yaml().read_text())
    doc[key] = value
    f = tmp_path / 'arm.yaml'
    f.write_text(yaml.safe_dump(doc))
    with pytest.raises(ParameterValueError) as e:
        robot_model(str(f), 0.0)
    assert words in str(e.value)
