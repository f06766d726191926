"""Node parameters as users set them (rrp3_ros.parameters.ValidatedParameters), in-process.

`ros2 param set /n x 3000` and a params file with `3000` send an INTEGER: a
double parameter takes it as the double and stays a double. Another type is
refused with the reason. The parameters come from a schema (rrp3_ros.settings)
and are declared with its descriptors.
"""
import pytest

from rrp3_ros.domains import lease_domain
from rrp3_ros.parameters import ValidatedParameters
from rrp3_ros.settings import parse_schema
from rrp3_ros.validation import ParameterValueError

SCHEMA = parse_schema({'params_test': {
    'stiffness': {'type': 'double', 'default_value': 2000.0, 'description': 'N/m',
                  'validation': {'gt_eq<>': [0.0]}},
    'point': {'type': 'double_array', 'default_value': [0.0, -0.45, 0.15],
              'description': 'a point', 'validation': {'fixed_size<>': [3]}},
    'seed': {'type': 'int', 'default_value': 0, 'description': 'a seed', 'read_only': True},
    'mode': {'type': 'string', 'default_value': 'a', 'description': 'a mode',
             'validation': {'one_of<>': [['a', 'b']]}},
}})


def build(p):
    if p['stiffness'] > 1e6:      # the node's own cross-check, after the schema's
        raise ParameterValueError(f'stiffness must be <= 1e6, got {p["stiffness"]}')
    return dict(p)


@pytest.fixture
def make_node():
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    lease = lease_domain()
    ctx = Context()
    rclpy.init(context=ctx, domain_id=lease.domain_id)
    nodes = []

    def make(**overrides):
        node = Node('params_test', context=ctx, enable_rosout=False,
                    parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
        nodes.append(node)
        return node
    try:
        yield make
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown(context=ctx)
        lease.release()


def test_integers_given_for_doubles_are_taken_as_doubles(make_node):
    from rclpy.parameter import Parameter
    T = Parameter.Type
    node = make_node(stiffness=3000, point=[0, 1, 2])       # a params file's `3000`, `[0, 1, 2]`
    params = ValidatedParameters(node, SCHEMA, build)
    assert params.settings['stiffness'] == 3000.0 and node.get_parameter('stiffness').type_ == T.DOUBLE
    assert node.get_parameter('point').type_ == T.DOUBLE_ARRAY
    assert params.settings['point'] == [0.0, 1.0, 2.0]
    (r,) = node.set_parameters([Parameter('stiffness', T.INTEGER, 1500)])   # ros2 param set ... 1500
    assert r.successful, r.reason
    p = node.get_parameter('stiffness')
    assert (p.type_, p.value, params.settings['stiffness']) == (T.DOUBLE, 1500.0, 1500.0)
    (r,) = node.set_parameters([Parameter('stiffness', T.INTEGER, -5)])     # still validated
    assert not r.successful and 'stiffness must be >= 0' in r.reason
    (r,) = node.set_parameters([Parameter('stiffness', T.DOUBLE, 2e6)])     # the cross-check
    assert not r.successful and 'stiffness must be <= 1e6' in r.reason
    (r,) = node.set_parameters([Parameter('mode', T.STRING, 'c')])
    assert not r.successful and "mode must be one of a, b, got 'c'" in r.reason
    (r,) = node.set_parameters([Parameter('stiffness', T.STRING, 'stiff')])
    assert not r.successful and 'type' in r.reason.lower()
    (r,) = node.set_parameters([Parameter('seed', T.INTEGER, 3)])           # read-only
    assert not r.successful
    assert node.get_parameter('stiffness').value == 1500.0


def test_a_wrong_type_at_start_names_the_parameter_and_the_type(make_node):
    node = make_node(stiffness='stiff')
    with pytest.raises(ParameterValueError, match=r"stiffness must be of type double, got 'stiff'"):
        ValidatedParameters(node, SCHEMA, build)
    node = make_node(point=[1.0, 2.0])
    with pytest.raises(ParameterValueError, match=r'point must have 3 values, got 2: \[1.0, 2.0\]'):
        ValidatedParameters(node, SCHEMA, build)


def test_every_schema_entry_is_declared_with_its_descriptor(make_node):
    """Type, default, description, read-only flag and the validation text
    (additional_constraints) of every entry, as `ros2 param describe` shows them;
    an unknown given name is not declared."""
    from rclpy.parameter import Parameter
    node = make_node(mode='b', bogus=1.0)
    ValidatedParameters(node, SCHEMA, build)
    assert not node.has_parameter('bogus')
    types = {'double': Parameter.Type.DOUBLE, 'double_array': Parameter.Type.DOUBLE_ARRAY,
             'int': Parameter.Type.INTEGER, 'string': Parameter.Type.STRING}
    for name, p in SCHEMA.params.items():
        (d,) = node.describe_parameters([name])
        assert d.type == types[p.type].value and d.description == p.description, name
        assert d.read_only == p.read_only and d.additional_constraints == p.constraints(), name
        value = node.get_parameter(name).value
        assert list(value) == p.default if p.type.endswith('_array') else (
            value == ('b' if name == 'mode' else p.default)), name
    assert node.describe_parameters(['stiffness'])[0].additional_constraints == '>= 0.0'


def test_control_spin_takes_its_subscriptions_and_serves_the_rest_of_the_node(make_node):
    """ControlSpin: the node's subscriptions on its own wait set, every
    message to its callback in order; its services still answer (through
    the executor, as soon as a request is there)."""
    import time
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64
    from rrp3_ros.spin import ControlSpin
    node = make_node()
    got = {'control': [], 'other': []}
    ctl = node.create_subscription(Float64, '/cs_control',
                                   lambda m: got['control'].append(m.data), 1)
    node.create_subscription(Float64, '/cs_other', lambda m: got['other'].append(m.data), 10)
    pub_c = node.create_publisher(Float64, '/cs_control', 10)
    pub_o = node.create_publisher(Float64, '/cs_other', 10)
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    spin = ControlSpin(node, ex, [ctl], service_period_s=0.01)

    def until(cond, what):
        end = time.monotonic() + 10.0
        while not cond():
            assert time.monotonic() < end, f'timed out waiting for {what}'
            spin.spin_once(0.05)
    until(lambda: pub_c.get_subscription_count() >= 1 and pub_o.get_subscription_count() >= 1,
          'matching')
    for i in range(5):            # one at a time: depth 1 keeps only the latest
        pub_c.publish(Float64(data=float(i)))
        until(lambda: len(got['control']) == i + 1, f'control message {i}')
    assert got['control'] == [0.0, 1.0, 2.0, 3.0, 4.0]
    pub_o.publish(Float64(data=7.0))
    until(lambda: got['other'], 'the other subscription')
    assert got['other'] == [7.0]
    # A service of the node (its parameter service) answers while it spins so.
    from rcl_interfaces.srv import GetParameters
    asker = make_node()
    client = asker.create_client(GetParameters, f'{node.get_fully_qualified_name()}/get_parameters')
    ask_ex = SingleThreadedExecutor(context=node.context)
    ask_ex.add_node(asker)
    until(lambda: client.service_is_ready(), 'the parameter service')
    future = client.call_async(GetParameters.Request(names=['use_sim_time']))

    def answered():
        ask_ex.spin_once(timeout_sec=0.0)
        return future.done()
    until(answered, 'the parameter service to answer')
    assert future.result().values[0].bool_value is False
    t0 = time.monotonic()
    assert spin.spin_once(0.05) == 0          # nothing to take: back after the timeout
    assert time.monotonic() - t0 < 2.0


def test_control_spin_returns_at_once_when_the_executor_ran_the_awaited_callback(make_node):
    """The executor's periodic turn waits on every entity of the node, the
    control subscription too, so it may run the very callback the caller
    waits for. spin_once then returns at once: waiting on would hold a
    lockstep step for the whole timeout (it did: ~2 % of the steps stalled
    for SERVICE_PERIOD_S)."""
    import time
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from std_msgs.msg import Float64
    from rrp3_ros.spin import ControlSpin
    node = make_node()
    got = []
    ctl = node.create_subscription(Float64, '/cs_awaited', lambda m: got.append(m.data), 1)
    pub = node.create_publisher(Float64, '/cs_awaited', 10)
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    end = time.monotonic() + 10.0
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < end, 'timed out waiting for matching'
        ex.spin_once(timeout_sec=0.01)
    probe = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
    for i in range(3):
        pub.publish(Float64(data=float(i)))
        # Wait (without taking) until the message is there: the first
        # spin_once of a new ControlSpin gives it to the executor's turn.
        probe.clear_entities()
        with ctl.handle:
            probe.add_subscription(ctl.handle)
        probe.wait(10 * 10**9)
        assert ctl.handle.pointer in probe.get_ready_entities('subscription'), f'message {i}'
        spin = ControlSpin(node, ex, [ctl], service_period_s=5.0)
        t0 = time.monotonic()
        assert spin.spin_once(5.0) >= 1
        assert got == [float(k) for k in range(i + 1)]
        # a wait that outlived its callback would take the whole 5 s
        assert time.monotonic() - t0 < 2.5, f'message {i}: spin_once waited on after its callback'


def test_use_sim_time_can_be_set_while_a_control_spin_waits(make_node):
    """`ros2 param set /n use_sim_time true|false` while the node spins with
    ControlSpin: rclpy creates, then destroys, the node's /clock subscription
    (its TimeSource) inside the parameter service's callback. A wait set that
    still held the destroyed one raised InvalidHandle ("cannot use
    Destroyable because destruction was requested") and killed the node. Set
    here through the parameter service from another node, as `ros2 param
    set` does, and in-process between two spins; the control subscription
    keeps delivering throughout."""
    import time
    from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from std_msgs.msg import Float64
    from rrp3_ros.spin import ControlSpin
    node = make_node()
    got = []
    ctl = node.create_subscription(Float64, '/cs_sim_time', lambda m: got.append(m.data), 1)
    pub = node.create_publisher(Float64, '/cs_sim_time', 10)
    ex = SingleThreadedExecutor(context=node.context)
    ex.add_node(node)
    spin = ControlSpin(node, ex, [ctl], service_period_s=0.05)
    asker = make_node()
    client = asker.create_client(SetParameters, f'{node.get_fully_qualified_name()}/set_parameters')
    ask_ex = SingleThreadedExecutor(context=node.context)
    ask_ex.add_node(asker)

    def until(cond, what):
        end = time.monotonic() + 10.0
        while not cond():
            assert time.monotonic() < end, f'timed out waiting for {what}'
            spin.spin_once(0.02)
            ask_ex.spin_once(timeout_sec=0.0)
    until(lambda: pub.get_subscription_count() >= 1 and client.service_is_ready(), 'matching')
    clock_subs = []
    for k, value in enumerate([True, False, True, False]):
        future = client.call_async(SetParameters.Request(parameters=[ParameterMsg(
            name='use_sim_time', value=ParameterValue(type=ParameterType.PARAMETER_BOOL,
                                                      bool_value=value))]))
        until(future.done, f'the set of use_sim_time = {value}')
        assert future.result().results[0].successful
        assert node.get_parameter('use_sim_time').value is value
        clock_subs.append(sum(s.topic_name == '/clock' for s in node.subscriptions))
        n = len(got)
        pub.publish(Float64(data=float(k)))
        until(lambda: len(got) > n, f'a control message after use_sim_time = {value}')
        assert got[-1] == float(k)
    assert clock_subs == [1, 0, 1, 0]        # rclpy did create and destroy /clock's
    # In-process, between two spins (no executor turn in between).
    for value in (True, False):
        (r,) = node.set_parameters([Parameter('use_sim_time', Parameter.Type.BOOL, value)])
        assert r.successful
        n = len(got)
        pub.publish(Float64(data=9.0))
        until(lambda: len(got) > n, f'a control message after the in-process set {value}')


def test_an_empty_array_default_is_declared_with_its_type(make_node):
    """rclpy types [] as a byte array: a double_array whose default is [] (the
    controller's q_rest, the operational laws' orientation_desired) is declared
    as a double array holding [], and takes a value of its type later."""
    from rclpy.parameter import Parameter
    schema = parse_schema({'params_test': {
        'rest': {'type': 'double_array', 'default_value': [], 'description': 'a pose'}}})
    node = make_node()
    params = ValidatedParameters(node, schema, dict)
    assert params.values['rest'] == [] and list(node.get_parameter('rest').value) == []
    assert node.get_parameter('rest').type_ == Parameter.Type.DOUBLE_ARRAY
    result = node.set_parameters([Parameter('rest', Parameter.Type.DOUBLE_ARRAY, [0.5, 1.0])])
    assert result[0].successful, result[0].reason
    assert params.values['rest'] == [0.5, 1.0]


def test_an_empty_list_given_for_a_numeric_array_is_the_empty_array(make_node):
    """`-p rest:=[]` or a params file's `rest: []` reaches rclpy without a type
    (an override of type NOT_SET): for a double array it is [], then checked by
    the schema like any value."""
    from rclpy.parameter import Parameter
    schema = parse_schema({'params_test': {
        'rest': {'type': 'double_array', 'default_value': [1.0], 'description': 'a pose'},
        'three': {'type': 'double_array', 'default_value': [1.0, 2.0, 3.0], 'description': 'x',
                  'validation': {'fixed_size<>': [3]}}}})
    params = ValidatedParameters(make_node(rest=None), schema, dict)      # value None: NOT_SET
    assert params.values['rest'] == []
    with pytest.raises(ParameterValueError, match='three must have 3 values'):
        ValidatedParameters(make_node(three=None), schema, dict)
    assert Parameter('x', value=None).type_ == Parameter.Type.NOT_SET
