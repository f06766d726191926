"""One schema per node: every entry reaches the node's declared ROS parameter,
`--help`, the scenario loader and fast mode; a parameter added to a law's
schema entry flows through all of them with nothing else changed.

The nodes are the real ones (SimulatorNode, ControllerNode, RecorderNode)
in-process on a real rclpy context in a leased domain; `--help` runs the
installed executables.
"""
import copy
import subprocess

import numpy as np
import pytest
import yaml

from rrp3_controllers import settings as cs
from rrp3_controllers.laws import LAWS
from rrp3_ros import settings as st
from rrp3_ros.domains import lease_domain
from rrp3_ros.parameters import BUILTIN
from rrp3_ros.validation import ParameterValueError
from rrp3_sim.processes import executable
from rrp3_sim.scenario import ScenarioError, load_scenario
from rrp3_description import load_robot
from rrp3_sim.settings import for_robot, recorder_schema, simulator_schema, simulator_settings


@pytest.fixture
def ros_args():
    """init(*args) -> rclpy.init of the default context with these --ros-args,
    in a leased domain; shut down afterwards."""
    import rclpy
    lease = lease_domain()
    made = []

    def init(*args):
        rclpy.init(args=['test', '--ros-args', *args] if args else None,
                   domain_id=lease.domain_id)
        made.append(True)
    try:
        yield init
    finally:
        if made and rclpy.ok():
            rclpy.shutdown()
        lease.release()


def _node(kind: str):
    if kind == 'simulator':
        from rrp3_sim.nodes.simulator import SimulatorNode
        return SimulatorNode()
    if kind == 'recorder':
        from rrp3_sim.nodes.recorder import RecorderNode
        return RecorderNode()
    from rrp3_controllers.node import ControllerNode
    return ControllerNode()


def _close(kind: str, obj) -> None:
    if kind == 'recorder':
        obj.bag.close()
    obj.destroy_node()


def _assert_declared(node, schema: st.Schema, given: dict) -> None:
    from rclpy.parameter import Parameter
    from rrp3_ros.parameters import ros_type
    declared = set(node.get_parameters_by_prefix('')) - set(BUILTIN)
    assert declared == set(schema.params), declared ^ set(schema.params)
    for name, p in schema.params.items():
        (d,) = node.describe_parameters([name])
        value = node.get_parameter(name).value
        if p.type.endswith('_array'):
            value = list(value)
        assert value == given.get(name, p.default), name
        # rclpy types an empty list as a byte array whatever the descriptor says
        # (ROS 2 cannot type []): a read-only empty default (initial_positions:
        # the robot's home) is declared so, with its value []; a writable one
        # (q_rest) is declared with its type, then set to [] (rrp3_ros.parameters).
        kind = (Parameter.Type.BYTE_ARRAY if p.type.endswith('_array') and value == []
                and p.read_only else Parameter.Type[ros_type(p).name])
        assert d.type == kind.value, name
        assert d.description == p.description and d.read_only == p.read_only, name
        assert d.additional_constraints == p.constraints(), name
        assert node.get_parameter(name).type_ == kind, name


@pytest.mark.parametrize('kind, law', [('simulator', None), ('recorder', None)]
                         + [('controller', law) for law in LAWS])
def test_every_schema_entry_is_a_declared_parameter(kind, law, ros_args, tmp_path):
    if kind == 'controller':
        schema, given = cs.law_schema(law), {'controller': law}
        ros_args('-p', f'controller:={law}')
    elif kind == 'recorder':
        schema, given = recorder_schema(), {'bag': str(tmp_path / 'bag')}
        ros_args('-p', f'bag:={tmp_path / "bag"}')
    else:
        schema, given = simulator_schema(), {'wall.stiffness': 3000.0}
        ros_args('-p', 'wall.stiffness:=3000')        # an integer for a double
    obj = _node(kind)
    try:
        _assert_declared(obj.node, schema, given)
    finally:
        _close(kind, obj)


def _help(exe: str) -> str:
    r = subprocess.run([executable(exe), '--help'], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.parametrize('exe, schema', [('simulator', simulator_schema),
                                         ('recorder', recorder_schema)])
def test_help_lists_every_entry_with_its_default(exe, schema):
    text = _help(exe)
    for p in schema().params.values():
        assert f'  {p.name} ({p.default!r})' in text, p.name
        assert p.description.split()[0] in text, p.name


def test_controller_help_lists_every_law_with_its_defaults():
    text = _help('controller')
    full = cs.schema()
    for name in cs.node_parameters(full):
        assert f'  {name} ({full.params[name].default!r})' in text, name
    for law in LAWS:
        section = text.split(f'  {law} [', 1)[1].split('\n  ' + next(
            (n for n in list(LAWS)[list(LAWS).index(law) + 1:]), 'END') + ' [', 1)[0]
        for p in LAWS[law].parameters:
            assert f'      {p} ({cs.defaults(law)[p]!r})' in section, (law, p)


def _scenario(tmp_path, doc: dict):
    path = tmp_path / 'sc.yaml'
    path.write_text(yaml.safe_dump({'duration': 0.01, **doc}))
    return load_scenario(path)


def _wrong(p: st.Param):
    return 'text' if p.type != 'string' else 3


def test_every_schema_entry_reaches_the_scenario_loader_and_fast_mode(tmp_path):
    """Every entry is a key of the scenario's section (given: taken; a wrong
    type: refused naming the key); the resolved sections hold every entry,
    which fast mode builds its settings from."""
    from rrp3_sim import fast
    from rrp3_sim.scenario import RECORDER_RUNNER_OWNED, RUNNER_OWNED
    sim = simulator_schema()
    for name, p in sim.params.items():
        if name in RUNNER_OWNED:
            continue
        sc = _scenario(tmp_path, {'simulator': {name: p.default},
                                  'controller': {'controller': 'joint_pd_gravity'}})
        assert sc.simulator[name] == p.default
        with pytest.raises(ScenarioError, match=name.replace('.', r'\.')):
            _scenario(tmp_path, {'simulator': {name: _wrong(p)},
                                 'controller': {'controller': 'joint_pd_gravity'}})
    for name, p in recorder_schema().params.items():
        if name in RECORDER_RUNNER_OWNED:
            continue
        sc = _scenario(tmp_path, {'recorder': {name: p.default},
                                  'controller': {'controller': 'joint_pd_gravity'}})
        assert sc.recorder[name] == p.default
    for law in LAWS:
        schema = cs.law_schema(law)
        given = {n: p.default for n, p in schema.params.items() if n != 'expected_subscribers'}
        sc = _scenario(tmp_path, {'controller': given})
        assert set(sc.controller) == set(schema.params), law
        assert set(sc.simulator) == set(sim.params)
        for name, p in schema.params.items():
            if name in ('controller', 'expected_subscribers'):
                continue
            with pytest.raises(ScenarioError, match=name):
                _scenario(tmp_path, {'controller': {'controller': law, name: _wrong(p)}})
        sim_settings, robot, ctl = fast._settings(sc)
        assert type(ctl['law']) is LAWS[law] and sim_settings.end_time == sc.duration


@pytest.fixture
def fake_gain(monkeypatch):
    """joint_pd_gravity with one more parameter, `fake_gain`: only its schema
    entry (a temp schema: the shipped one plus the entry and its default for
    the law under `laws`) and the law class naming it. Returns what the
    law's constructor saw."""
    full = cs.schema()
    doc = {full.node: {}}
    for name, p in full.params.items():
        entry = {'type': p.type, 'default_value': p.default, 'description': p.description,
                 'read_only': p.read_only}
        if p.validation:
            entry['validation'] = p.validation
        doc[full.node][name] = entry
    doc[full.node]['fake_gain'] = {
        'type': 'double', 'default_value': 1.0, 'description': 'A fake gain of the tests.',
        'validation': {'bounds<>': [0.0, 10.0]}}
    doc['laws'] = copy.deepcopy(full.extra['laws'])
    doc['laws']['joint_pd_gravity']['fake_gain'] = 2.5
    fake = st.parse_schema(doc)
    seen = []
    base = LAWS['joint_pd_gravity']

    class WithFakeGain(base):
        parameters = base.parameters + ('fake_gain',)

        def __init__(self, robot, fake_gain, **kw):
            super().__init__(robot, **kw)
            self.fake_gain = fake_gain
            seen.append(fake_gain)
    monkeypatch.setitem(LAWS, 'joint_pd_gravity', WithFakeGain)
    monkeypatch.setattr(cs, 'schema', lambda laws=None: (cs.check_schema(fake, LAWS), fake)[1])
    return seen


def test_a_new_law_parameter_flows_through_from_its_schema_entry(fake_gain, tmp_path, ros_args):
    from rclpy.parameter import Parameter
    from rrp3_controllers import node as controller_node
    from rrp3_sim import fast
    # defaults and --help
    assert cs.defaults('joint_pd_gravity')['fake_gain'] == 2.5
    assert 'fake_gain' not in cs.defaults('joint_inverse_dynamics')
    assert '      fake_gain (2.5)' in controller_node._help()
    assert 'fake_gain' in controller_node._params_file('joint_pd_gravity')
    # the scenario loader: checked by its entry's validation
    sc = _scenario(tmp_path, {'controller': {'controller': 'joint_pd_gravity', 'fake_gain': 7.0}})
    assert sc.controller['fake_gain'] == 7.0
    with pytest.raises(ScenarioError, match=r'fake_gain must be in \[0.0, 10.0\], got 11.0'):
        _scenario(tmp_path, {'controller': {'controller': 'joint_pd_gravity', 'fake_gain': 11.0}})
    with pytest.raises(ScenarioError, match='controller.fake_gain: not a parameter of '
                                            'joint_inverse_dynamics'):
        _scenario(tmp_path, {'controller': {'controller': 'joint_inverse_dynamics',
                                            'fake_gain': 1.0}})
    # fast mode: the law gets it
    del fake_gain[:]
    fast.simulate(sc)
    assert fake_gain == [7.0]
    # the node: declared with its descriptor, given at start, set at run time
    ros_args('-p', 'fake_gain:=4')
    ctl = controller_node.ControllerNode()
    try:
        _assert_declared(ctl.node, cs.law_schema('joint_pd_gravity'), {'fake_gain': 4.0})
        assert ctl.law.fake_gain == 4.0
        (r,) = ctl.node.set_parameters([Parameter('fake_gain', Parameter.Type.DOUBLE, 6.0)])
        assert r.successful, r.reason
        assert ctl.law.fake_gain == 6.0
        (r,) = ctl.node.set_parameters([Parameter('fake_gain', Parameter.Type.DOUBLE, -1.0)])
        assert not r.successful and 'fake_gain must be in [0.0, 10.0]' in r.reason
        assert ctl.law.fake_gain == 6.0
    finally:
        ctl.destroy_node()


def test_q_desired_outside_the_joint_limits_is_refused_at_start_and_when_set(ros_args):
    """robot.yaml's limits (joint2, prismatic: [-0.3, 0] m), as an unreachable
    x_desired is reported: the parameter, the joint and its limits."""
    from rclpy.parameter import Parameter
    from rrp3_controllers.node import ControllerNode
    with pytest.raises(ParameterValueError, match=r'q_desired = \[0.6, 0.2, 0.4\] is outside '
                                                   r'the joint limits .*joint2 = 0.2 outside '
                                                   r'\[-0.3, 0\]'):
        cs.resolve({'controller': 'adaptive', 'q_desired': [0.6, 0.2, 0.4]})
    ros_args('-p', 'q_desired:=[0.6,0.2,0.4]')
    with pytest.raises(ParameterValueError, match='outside the joint limits'):
        ControllerNode()
    import rclpy
    rclpy.shutdown()
    ros_args()
    ctl = ControllerNode()
    try:
        (r,) = ctl.node.set_parameters([Parameter('q_desired', Parameter.Type.DOUBLE_ARRAY,
                                                  [4.0, -0.1, 0.0])])
        assert not r.successful and 'joint1 = 4 outside [-3.14159, 3.14159]' in r.reason, r.reason
        np.testing.assert_array_equal(ctl.core.settings['target'], cs.defaults(
            'joint_pd_gravity')['q_desired'])                  # unchanged
        (r,) = ctl.node.set_parameters([Parameter('q_desired', Parameter.Type.DOUBLE_ARRAY,
                                                  [0.3, -0.2, 0.1])])
        assert r.successful, r.reason
    finally:
        ctl.destroy_node()


def test_refusals_print_plain_numbers():
    """No numpy repr in a refusal: numpy values given (as code and sweeps pass
    them) are printed as plain numbers."""
    for given, words in (({'wall.normal': np.zeros(3)}, 'wall.normal must be non-zero, got '
                                                       '[0.0, 0.0, 0.0]'),
                         ({'safe_damping': np.array([1.0, -2.0, 0.5])},
                          'safe_damping must be >= 0.0, got [1.0, -2.0, 0.5]'),
                         ({'payload_mass': np.float64(-1.0)}, 'payload_mass must be >= 0.0, '
                                                              'got -1.0'),
                         ({'initial_positions': [np.float64(0.0), np.float64(0.1)]},
                          'initial_positions must have 3 values (one per joint of rrp3: joint1, '
                          'joint2, joint3), got 2: [0.0, 0.1]')):
        with pytest.raises(ParameterValueError) as e:
            for_robot(simulator_settings(given), load_robot())     # the per-joint ones: sized
        assert str(e.value) == words and 'np.' not in str(e.value)
    from rrp3_ros import validation as v
    with pytest.raises(ParameterValueError) as e:
        v.vector('x', np.array([1.0, 2.0]) * np.float64(1.0), 3)
    assert 'np.' not in str(e.value)
    with pytest.raises(ParameterValueError) as e:
        v.scalar('y', [np.float64(1.0)])
    assert str(e.value) == 'y must be a number, got [1.0]'


def test_an_empty_list_given_at_start_is_refused_with_the_reason(ros_args, tmp_path):
    """`-p topics:=[]`: rclpy gives an empty list no type; refused (exit 2
    from the executable), naming the parameter and what to give instead."""
    from rrp3_sim.nodes.recorder import RecorderNode
    ros_args('-p', 'topics:=[]', '-p', f'bag:={tmp_path / "bag"}')
    with pytest.raises(ParameterValueError, match=r'topics must be of type string_array, got no '
                                                   r'value .*\[""\] for none'):
        RecorderNode()
