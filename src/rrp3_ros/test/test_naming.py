"""Topic names relative, as ros2_control's are (issue 22): how they resolve
with no namespace (today's names) and in one, the start guarantee's entries,
and the clock a suite node in a namespace follows (real rclpy nodes)."""
import pytest

from rrp3_ros import interfaces as itf
from rrp3_ros.domains import lease_domain
from rrp3_ros.gate import parse_expected_subscribers
from rrp3_ros.validation import ParameterValueError

#: The names the bags, the docs and the users have always had (no namespace).
ROOT_NAMES = {'/joint_states', '/ft_sensor/wrench', '/effort_controller/commands',
              '/controller/state', '/clock', '/ee_pose'}


def test_the_interface_names_are_relative_and_resolve_to_todays_names_with_no_namespace():
    assert all(not t.startswith('/') for t in itf.SUITE_TYPES)
    assert set(itf.SUITE_TOPICS) == ROOT_NAMES
    assert set(itf.suite_topics('/arm1')) == {'/arm1' + t for t in ROOT_NAMES}
    assert list(itf.SUITE_TOPICS.values()) == list(itf.SUITE_TYPES.values())


@pytest.mark.parametrize('name, namespace, node, resolved', [
    ('joint_states', '/', '', '/joint_states'),
    ('joint_states', '/arm1', '', '/arm1/joint_states'),
    ('joint_states', '/robots/arm1/', '', '/robots/arm1/joint_states'),
    ('/tf', '/arm1', '', '/tf'),
    ('~/state', '/arm1', 'controller', '/arm1/controller/state'),
    ('~/state', '/', 'ctl', '/ctl/state'),
])
def test_qualify_resolves_as_rcl_does(name, namespace, node, resolved):
    assert itf.qualify(name, namespace, node) == resolved


@pytest.mark.parametrize('args, words', [
    (('', '/'), 'non-empty'),
    (('x', 'arm1'), 'absolute namespace'),
    (('~/state', '/arm1'), "node's name"),
])
def test_qualify_refuses_what_it_cannot_resolve(args, words):
    with pytest.raises(ValueError, match=words):
        itf.qualify(*args)


def test_expected_subscribers_take_relative_names_and_the_names_with_no_namespace_alike():
    topics = (itf.JOINT_STATES, itf.CLOCK)
    got = parse_expected_subscribers('expected_subscribers', ['joint_states=2', '/clock=1'], topics)
    assert got == {itf.JOINT_STATES: 2, itf.CLOCK: 1}
    assert parse_expected_subscribers('e', ['/joint_states=2'], topics) == \
        parse_expected_subscribers('e', ['joint_states=2'], topics)
    with pytest.raises(ParameterValueError, match=r"'/arm1/joint_states=2' names no topic.*"
                                                  r"/joint_states, /clock"):
        parse_expected_subscribers('e', ['/arm1/joint_states=2'], topics)


@pytest.fixture
def context():
    import rclpy
    from rclpy.context import Context
    lease = lease_domain()
    made = []

    def make(*ros_args):
        ctx = Context()
        rclpy.init(args=['test', '--ros-args', *ros_args], context=ctx, domain_id=lease.domain_id)
        made.append(ctx)
        return ctx
    try:
        yield make
    finally:
        for ctx in made:
            rclpy.shutdown(context=ctx)
        lease.release()


@pytest.mark.parametrize('ros_args, ns', [((), ''), (('-r', '__ns:=/arm1'), '/arm1')])
def test_a_suite_node_follows_the_clock_of_its_namespace(context, ros_args, ns):
    from rclpy.parameter import Parameter
    from rrp3_ros.naming import resolved, suite_node, suite_topics_of
    node = suite_node('controller', context=context(*ros_args), enable_rosout=False,
                      parameter_overrides=[Parameter('use_sim_time', Parameter.Type.BOOL, True)])
    try:
        # rclpy's TimeSource subscribes to /clock; the local rule puts it in the namespace.
        assert [s.topic_name for s in node.subscriptions] == [f'{ns}/clock']
        assert suite_topics_of(node) == itf.suite_topics(ns or '/')
        assert resolved(node, itf.CONTROLLER_STATE) == f'{ns}/controller/state'
        assert resolved(node, '/tf') == '/tf'
        with pytest.raises(ParameterValueError, match="topics: 'bad name' is not a valid topic name"):
            resolved(node, 'bad name')
    finally:
        node.destroy_node()
