"""The closed loop over ROS 2 topics: simulator and controller as real processes."""
import math
import time

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from geometry_msgs.msg import PoseStamped, WrenchStamped

from rrp3_ros import interfaces as itf
from rrp3_description import load_robot
from rrp3_msgs.msg import ControllerState

from harness import CONTROLLER_LISTENERS, SIMULATOR_LISTENERS, call_service, stamp_s

ROBOT = load_robot()


def positions(msgs):
    return np.array([m.position for m in msgs])


def wait_sim_time(probe, box, t, timeout):
    probe.wait_for(lambda: box and stamp_s(box[-1]) >= t, timeout, f'sim time {t} s')


def without_copies_of_state_0(items: list, key) -> list:
    """items with the leading copies of the t = 0 item dropped, after checking
    that they are copies (key(item): what must be equal). The lockstep start
    publishes state 0 every 0.25 s until a controller answers it (README,
    "Lockstep protocol"), so how many copies of it a listener hears (and how
    many answers a slow first answer draws) depends on start-up timing;
    every later state is published, and answered, once."""
    copies = 0
    while copies + 1 < len(items) and stamp_s(items[copies + 1]) == 0.0:
        copies += 1
    assert [key(x) for x in items[1:copies + 1]] == [key(items[0])] * copies, \
        'a copy of state 0 (or of its answer) differs from the first'
    return items[copies:]


def test_pd_gravity_converges_to_q_desired(ros):
    q_des = [0.6, -0.05, 0.4]
    probe = ros.probe()
    states = probe.listen('/controller/state', ControllerState)
    ros.start('simulator', 'simulator', params={'mode': 'lockstep'})
    ros.start('controller', 'controller', params={
        'controller': 'joint_pd_gravity', 'q_desired': q_des,
        'expected_subscribers': probe.expected_subscribers(CONTROLLER_LISTENERS)})
    probe.wait_for(lambda: states and stamp_s(states[-1]) >= 4.0, 60, '4 s of sim time')
    late = [s for s in states if stamp_s(s) >= 3.0]
    assert late, ros.logs()
    err = np.array([s.error for s in late])
    assert np.max(np.abs(err)) < 1e-3, (np.max(np.abs(err), axis=0), ros.logs())
    # The error reported is the real one: reference - measured joint position.
    np.testing.assert_allclose(late[-1].reference, q_des)
    np.testing.assert_allclose(np.array(late[-1].measurement) + late[-1].error, q_des, atol=1e-12)


def test_inverse_dynamics_tracks_a_quintic_in_lockstep(ros):
    from rrp3_controllers.trajectory import Quintic
    q0, goal = np.array([0.0, -0.15, 0.0]), np.array([1.0, -0.25, 0.8])
    probe = ros.probe()
    states = probe.listen('/controller/state', ControllerState)
    ros.start('controller', 'controller', params={
        'controller': 'joint_inverse_dynamics', 'q_desired': goal, 'trajectory_duration': 2.0,
        'expected_subscribers': probe.expected_subscribers(CONTROLLER_LISTENERS)})
    # The simulator starts once the probe is matched with the controller's
    # state publisher: the probe hears the answer to the first state.
    sub = next(s for s in probe.node.subscriptions if s.topic_name == '/controller/state')
    probe.wait_for(lambda: sub.get_publisher_count() >= 1, 60, 'the controller state publisher')
    ros.start('simulator', 'simulator', params={'mode': 'lockstep', 'initial_positions': q0})
    probe.wait_for(lambda: states and stamp_s(states[-1]) >= 2.5, 60, '2.5 s of sim time')
    with probe.lock:
        got = without_copies_of_state_0(list(states), lambda s: (
            tuple(s.reference), tuple(s.measurement), tuple(s.error), tuple(s.effort)))
    t = np.array([stamp_s(s) for s in got])
    err = np.array([s.error for s in got])
    ref = np.array([s.reference for s in got])
    # The controller answers only once the probe is matched: it sees the whole run.
    assert t[0] == 0.0 and t[-1] >= 2.5
    assert np.all(np.diff(t) > 0) and len(t) == round(t[-1] * 1000) + 1
    # The reference is the rest-to-rest quintic from q0 (the first state, t = 0) ...
    quintic = Quintic(q0, goal, 0.0, 2.0)
    np.testing.assert_allclose(ref, [quintic(ti)[0] for ti in t], atol=1e-12)
    # ... and the arm tracked it throughout.
    assert np.max(np.abs(err)) < 1e-3, np.max(np.abs(err), axis=0)


def _lockstep_run(ros, n):
    probe = ros.probe()
    box = probe.listen(itf.JOINT_STATES, JointState)
    # The controller and this probe: the probe hears state 0.
    sim = ros.start('simulator', 'simulator', params={
        'mode': 'lockstep', 'initial_positions': [0.2, -0.1, 0.3],
        'expected_subscribers': probe.expected_subscribers(SIMULATOR_LISTENERS)})
    ctl = ros.start('controller', 'controller', params={'q_desired': [0.7, -0.2, -0.4]})
    # The state of step n - 1 (every one before it has arrived: reliable, in order).
    probe.wait_for_message(box, lambda m: m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                           >= (n - 1) * 1_000_000, 60, f'{n} joint states')
    with probe.lock:
        msgs = without_copies_of_state_0(list(box), lambda m: (
            tuple(m.position), tuple(m.velocity), tuple(m.effort)))[:n]
    ctl.stop()
    sim.stop()
    probe.msgs[itf.JOINT_STATES] = []
    return [(m.header.stamp.sec, m.header.stamp.nanosec, tuple(m.position), tuple(m.velocity),
             tuple(m.effort)) for m in msgs]


def test_lockstep_runs_are_identical(ros, tmp_path):
    from harness import Ros
    first = _lockstep_run(ros, 1500)
    other = Ros(tmp_path / 'second')
    try:
        second = _lockstep_run(other, 1500)
    finally:
        other.close()
    # Stamps are consecutive steps: nothing lost, nothing duplicated.
    stamps = [s * 10**9 + ns for s, ns, *_ in first]
    assert stamps == [k * 1_000_000 for k in range(len(stamps))]
    assert first == second


def test_watchdog_applies_the_safe_effort_when_the_controller_dies(ros):
    probe = ros.probe()
    box = probe.listen(itf.JOINT_STATES, JointState, depth=10000)
    sim = ros.start('simulator', 'simulator', params={
        'mode': 'lockstep', 'lockstep_timeout': 0.3,
        'expected_subscribers': probe.expected_subscribers(SIMULATOR_LISTENERS)})
    ctl = ros.start('controller', 'controller')
    wait_sim_time(probe, box, 1.0, 60)
    ctl.stop()                                       # the process has exited
    t_kill = stamp_s(box[-1])
    wait_sim_time(probe, box, t_kill + 0.3, 30)     # it keeps stepping, and publishing
    assert sim.alive(), sim.output()
    last = box[-1]
    q, qd = np.array(last.position), np.array(last.velocity)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(qd))
    # The effort applied in the last step is gravity hold with damping, from the
    # state at the start of that step (the previous message).
    prev = box[-2]
    qp, qdp = np.array(prev.position), np.array(prev.velocity)
    expected = ROBOT.gravity(qp) - np.array([2.0, 20.0, 0.5]) * qdp
    np.testing.assert_allclose(last.effort, expected, atol=1e-9)
    out = sim.output()
    assert 'no answer within lockstep_timeout' in out


def test_realtime_watchdog_and_bad_commands_keep_the_state_finite(ros):
    probe = ros.probe()
    box = probe.listen(itf.JOINT_STATES, JointState, depth=10000)
    pub = probe.publisher(itf.EFFORT_COMMANDS, Float64MultiArray)
    sim = ros.start('simulator', 'simulator', params={'mode': 'realtime', 'command_timeout': 0.05})
    probe.wait_for(lambda: len(box) > 50 and pub.get_subscription_count() > 0, 30,
                   'joint states, and the simulator subscribed to our commands')
    for data in ([math.nan, 0.0, 0.0], [1.0, 2.0], [math.inf, 1.0, 1.0], [0.0] * 4):
        for _ in range(20):
            pub.publish(Float64MultiArray(data=data))
            time.sleep(0.005)
    probe.wait_for(lambda: 'rejected command' in sim.output(), 10, 'the rejections')
    n = len(box)
    probe.wait_for(lambda: len(box) > n + 200, 10, '200 more states after the rejections')
    with probe.lock:
        msgs = list(box)
    assert sim.alive(), sim.output()
    for m in msgs:
        assert np.all(np.isfinite(m.position)) and np.all(np.isfinite(m.velocity))
        assert np.all(np.isfinite(m.effort))
    # None of them was applied: the effort is the safe one throughout.
    for prev, m in zip(msgs[-200:-1], msgs[-199:]):
        expected = ROBOT.gravity(np.array(prev.position)) - np.array([2.0, 20.0, 0.5]) * np.array(prev.velocity)
        np.testing.assert_allclose(m.effort, expected, atol=1e-9)
    # A valid command is then applied: some state after it carries it as its
    # effort (any, not the newest: the watchdog takes over again 50 ms after
    # the last command, and the probe may hear the states late).
    n_valid = len(box)
    for _ in range(50):
        pub.publish(Float64MultiArray(data=[0.0, 1.5, 0.25]))
        time.sleep(0.002)
    probe.wait_for_message(box, lambda m: list(m.effort) == [0.0, 1.5, 0.25], 10,
                           'the valid command applied', start=n_valid)
    out = sim.output()
    assert 'rejected command' in out and 'non-finite' in out
    assert 'no valid command' in out


def test_external_zero_effort_controller_conserves_energy(ros):
    """An untagged controller (the probe) answers each state with zero effort."""
    probe = ros.probe()
    pub = probe.publisher(itf.EFFORT_COMMANDS, Float64MultiArray)
    states = []

    def answer(msg):
        states.append(msg)
        pub.publish(Float64MultiArray(data=[0.0, 0.0, 0.0]))
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    probe.node.create_subscription(JointState, itf.JOINT_STATES, answer,
                                   QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    q0 = [0.0, -0.28, -math.pi / 4]
    # A lockstep_timeout far above the probe's worst answer time on a loaded
    # machine: every step is the probe's zero effort, never the safe effort
    # (a with-load run once saw the probe 1 s late, and gravity_hold's damping
    # took 5e-4 of the energy).
    ros.start('simulator', 'simulator', params={'mode': 'lockstep', 'initial_positions': q0,
                                                'lockstep_timeout': 60.0})
    probe.wait_for(lambda: len(states) >= 5001, 90, '5 s of sim time')
    ms = states[:5001]
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in ms]
    assert stamps == [k * 1_000_000 for k in range(5001)]
    e = np.array([ROBOT.total_energy(np.array(m.position), np.array(m.velocity)) for m in ms])
    assert np.max(np.abs(e - e[0])) / abs(e[0]) < 1e-6
    assert abs(ms[-1].position[2] - q0[2]) > 0.5        # it swung


def test_wall_contact_at_rest_force_is_stiffness_times_penetration(ros):
    k = 3000.0
    point, normal = [0.0, -0.40, 0.15], [0.0, 1.0, 0.0]
    probe = ros.probe()
    wrenches = probe.listen(itf.WRENCH, WrenchStamped, depth=10000)
    poses = probe.listen(itf.EE_POSE, PoseStamped, depth=10000)
    ros.start('simulator', 'simulator', params={
        'mode': 'lockstep', 'wall.enabled': True, 'wall.point': point, 'wall.normal': normal,
        'wall.stiffness': k, 'wall.damping': 30.0,
        'expected_subscribers': probe.expected_subscribers(SIMULATOR_LISTENERS)})
    # PD + g towards a pose behind the wall: it ends pressed against it, at rest.
    ros.start('controller', 'controller', params={'q_desired': [0.0, -0.1, 0.0]})
    wait_sim_time(probe, poses, 3.0, 60)
    p = poses[-1]
    wait_sim_time(probe, wrenches, stamp_s(p), 30)     # its wrench (topics arrive independently)
    with probe.lock:
        w = {stamp_s(m): m for m in wrenches}[stamp_s(p)]
    assert w.header.frame_id == 'base_link'
    pos = np.array([p.pose.position.x, p.pose.position.y, p.pose.position.z])
    delta = float(np.dot(np.array(point) - pos, normal))
    assert delta > 1e-3
    f = np.array([w.wrench.force.x, w.wrench.force.y, w.wrench.force.z])
    np.testing.assert_allclose(f, k * delta * np.array(normal), rtol=1e-6, atol=1e-6)


def test_bad_parameters_are_refused_with_the_reason(ros):
    # At start: the node exits with status 2 and says why.
    for exe, params, words in (
            ('controller', {'controller': 'pid'}, ['unknown law', 'joint_pd_gravity']),
            ('controller', {'kp': [1.0, -1.0, 1.0]}, ['kp must be >= 0']),
            ('simulator', {'rate': -5.0}, ['rate must be > 0']),
            ('simulator', {'wall.stiffness': -5.0}, ['wall.stiffness must be >= 0.0, got -5.0']),
            ('simulator', {'wall.stiffness': 'stiff'}, ['wall.stiffness must be of type double']),
            ('simulator', {'initial_positions': [0.0, 0.2, 0.0]}, ['outside the limits']),
            ('simulator', {'expected_subscribers': ['/foo=1']},
             ['expected_subscribers', "'/foo=1' names no topic", '/joint_states, /ft_sensor/wrench']),
            ('controller', {'expected_subscribers': ['/controller/state=x']},
             ['expected_subscribers', 'must be TOPIC=N'])):
        child = ros.start(f'bad_{exe}', exe, params=params)
        child.proc.wait(timeout=30)
        out = child.output()
        assert child.proc.returncode == 2, out
        assert all(w in out for w in words), out
    # At run time: a set is refused with the reason, and the node keeps running.
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    # the wall off (its default); an integer for a double, as a user types it
    sim = ros.start('simulator', 'simulator', params={'wall.damping': 30})
    probe = ros.probe()
    client = probe.node.create_client(SetParameters, '/simulator/set_parameters')
    assert client.wait_for_service(timeout_sec=20)

    def set_param(name, value):
        if isinstance(value, list):
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
        elif isinstance(value, int):      # what `ros2 param set /simulator name 3000` sends
            pv = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
        else:
            pv = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        return call_service(client, SetParameters.Request(
            parameters=[Parameter(name=name, value=pv)])).results[0]
    # validated although the wall is off
    r = set_param('wall.stiffness', -5.0)
    assert not r.successful and 'wall.stiffness must be >= 0.0, got -5.0' in r.reason
    r = set_param('wall.normal', [0.0, 0.0, 0.0])
    assert not r.successful and 'wall.normal must be non-zero' in r.reason
    r = set_param('rate', 10.0)
    assert not r.successful          # read-only
    r = set_param('wall.stiffness', 3000)       # an integer: taken as 3000.0, stays a double
    assert r.successful, r.reason
    from rcl_interfaces.srv import GetParameters
    get = probe.node.create_client(GetParameters, '/simulator/get_parameters')
    assert get.wait_for_service(timeout_sec=20)
    (value,) = call_service(get, GetParameters.Request(names=['wall.stiffness'])).values
    assert (value.type, value.double_value) == (ParameterType.PARAMETER_DOUBLE, 3000.0)
    assert sim.alive(), sim.output()
