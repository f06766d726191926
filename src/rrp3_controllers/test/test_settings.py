"""rrp3_controllers.settings: the controller's schema against the laws, each
law's declared parameters and defaults, the joint limits of q_desired."""
import pytest

from rrp3_controllers import settings as cs
from rrp3_controllers.laws import LAWS
from rrp3_ros.validation import ParameterValueError


def test_each_law_declares_the_node_parameters_and_its_own_with_its_gains():
    full = cs.schema()
    own = cs.node_parameters(full)
    assert own == ['controller', 'expected_subscribers', 'trajectory_duration',
                   'robot_description', 'tip_link', 'robot_description_file', 'check_inertia',
                   'payload_mass']
    for name, law in LAWS.items():
        sch = cs.law_schema(name)
        assert list(sch.params)[:len(own)] == own and set(sch.params) == set(own) | set(law.parameters)
        d = cs.defaults(name)
        assert d['controller'] == name
        for p, value in full.extra['laws'][name].items():
            assert d[p] == value, (name, p)


def test_a_law_naming_a_parameter_the_schema_lacks_is_a_clear_error():
    class Broken(LAWS['joint_pd_gravity']):
        name = 'broken'
        parameters = ('kp', 'kd', 'q_desired', 'k_missing')
    with pytest.raises(ValueError, match='law broken reads k_missing, which the schema does '
                                         'not define'):
        cs.schema({**LAWS, 'broken': Broken})
    laws = {k: v for k, v in LAWS.items() if k != 'adaptive'}
    with pytest.raises(ValueError, match='laws.adaptive: no such law'):
        cs.schema(laws)


def test_an_unknown_law_and_a_foreign_parameter_are_refused():
    with pytest.raises(ParameterValueError, match="controller: unknown law 'pid'"):
        cs.resolve({'controller': 'pid'})
    with pytest.raises(ParameterValueError, match='f_desired: not a parameter of joint_pd_gravity'):
        cs.resolve({'controller': 'joint_pd_gravity', 'f_desired': [0.0, 1.0, 0.0]})


@pytest.mark.parametrize('law', [n for n, law in LAWS.items() if law.space == 'joint'])
def test_q_desired_must_be_inside_the_joint_limits(law):
    values, settings = cs.resolve({'controller': law, 'q_desired': [3.0, -0.3, -3.0]})
    assert settings['target'].tolist() == [3.0, -0.3, -3.0]          # the limits are inclusive
    for q, joint in (([0.0, 0.01, 0.0], 'joint2 = 0.01 outside [-0.3, 0]'),
                     ([3.2, -0.1, 0.0], 'joint1 = 3.2 outside [-3.14159, 3.14159]'),
                     ([0.0, -0.1, -4.0], 'joint3 = -4 outside [-3.14159, 3.14159]')):
        with pytest.raises(ParameterValueError) as e:
            cs.resolve({'controller': law, 'q_desired': q})
        assert joint in str(e.value) and 'q_desired' in str(e.value)
