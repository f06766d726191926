"""Robust on a busy machine (issue 8): realtime control under load, stale
commands, the bag's tail, repeated Ctrl-C, a simulator restarted under a
running controller. Real executables over Fast DDS; the loaded tests start
their own busy loops (harness.busy_loops)."""
import signal
import subprocess
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from rrp3_ros import interfaces as itf
from rrp3_description import load_robot
from rrp3_msgs.msg import ControllerState

from harness import CONTROLLER_LISTENERS, SIMULATOR_LISTENERS, busy_loops, stamp_s

ROBOT = load_robot()
LOWER, UPPER = np.array(ROBOT.lower), np.array(ROBOT.upper)


def command(effort, tag_ns=None):
    msg = Float64MultiArray(data=list(effort))
    if tag_ns is not None:
        msg.layout.dim = [MultiArrayDimension(label=itf.make_tag(tag_ns), size=3, stride=3)]
    return msg


def read_states(bag):
    """/controller/state of a bag, decoded by an independent reader (mcap)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        return [m for _, _, _, m in make_reader(f, decoder_factories=[DecoderFactory()])
                .iter_decoded_messages(topics=['/controller/state'])]


@pytest.mark.alone
@pytest.mark.timeout(180)
@pytest.mark.parametrize('law, target', [
    ('joint_pd_gravity', {'q_desired': [0.8, -0.05, 0.6]}),
    ('operational_inverse_dynamics', {'x_desired': [0.5, -0.25, 0.28]}),
])
def test_realtime_control_under_two_busy_loops_converges_and_stays_off_the_stops(
        ros, tmp_path, law, target):
    """8 s of sim time in realtime mode beside two busy loops; the controller's
    states are recorded by the recorder (a test probe in this process would
    lag behind under the load) and read back from the bag. The run starts once
    the controller's subscriptions are matched; the controller's own first
    answer waits for its listeners (the recorder) to match, which Fast DDS can
    take seconds for even on an idle machine (2.05 s seen): meanwhile the
    simulator steps on the safe effort."""
    bag = tmp_path / 'bag'
    with busy_loops(2):
        rec = ros.start('recorder', 'recorder', params={'bag': str(bag),
                                                        'topics': ['/controller/state']})
        # The run starts once the controller's subscriptions are matched (the
        # start guarantee), not after however long it takes to start beside
        # the busy loops: it answers from the first states on.
        sim = ros.start('simulator', 'simulator', params={
            'mode': 'realtime', 'end_time': 8.0,
            'expected_subscribers': [f'{t}={n}' for t, n in SIMULATOR_LISTENERS.items()]})
        ctl = ros.start('controller', 'controller', params={
            'controller': law, **target,
            'expected_subscribers': ['/effort_controller/commands=1', '/controller/state=1']})
        assert sim.proc.wait(timeout=150) == 0, ros.logs()
        assert ctl.stop() == 0 and rec.stop() == 0, ros.logs()
    states = read_states(bag)
    t = np.array([stamp_s(s) for s in states])
    # (realtime: the simulator steps on the safe effort until the controller's first answer)
    assert t[0] < 4.0 and t[-1] > 7.9, (t[:3], t[-3:])
    assert len(states) > 1000, ros.logs()
    if law == 'joint_pd_gravity':
        # Never at a joint stop (the arm once ended pinned at q = (pi, 0, pi)) ...
        q = np.array([s.measurement for s in states])
        assert np.all(q > LOWER + 1e-3) and np.all(q < UPPER - 1e-3), (q.min(axis=0), q.max(axis=0))
    assert np.all(np.isfinite([s.effort for s in states]))
    # ... and converged to the target within 1e-3.
    err = np.array([s.error for s, ti in zip(states, t) if ti >= 7.0])
    assert np.max(np.abs(err)) < 1e-3, (np.max(np.abs(err), axis=0), sim.output()[-1500:])


@pytest.mark.alone
def test_a_stale_command_burst_is_dropped_and_only_the_newest_is_applied(ros):
    probe = ros.probe()
    box = probe.listen(itf.JOINT_STATES, JointState, depth=20000)
    pub = probe.publisher(itf.EFFORT_COMMANDS, Float64MultiArray)
    sim = ros.start('simulator', 'simulator', params={'mode': 'realtime'})
    probe.wait_for(lambda: box and stamp_s(box[-1]) >= 0.5 and pub.get_subscription_count() > 0,
                   30, 'the simulator stepping and subscribed to our commands')
    # Answers to old states (t = 0 .. 0.1 s) when the simulator is past 0.5 s:
    # older than command_timeout (0.1 s), so none may be applied.
    stale = [0.0, 7.0, 0.0]
    for k in range(50):
        pub.publish(command(stale, k * 1_000_000))
    # (the depth-1 subscription keeps the newest of them; it is taken and dropped)
    n = len(box)
    probe.wait_for(lambda: len(box) > n + 100, 10, '100 more states')
    # A burst of fresh untagged commands: the last one wins, none after it.
    burst = [[0.0, 2.0 + 0.01 * k, 0.0] for k in range(50)]
    for u in burst:
        pub.publish(command(u))
    probe.wait_for(lambda: list(box[-1].effort) == burst[-1], 10, 'the newest command applied')
    n = len(box)
    probe.wait_for(lambda: len(box) > n + 100, 10, '100 more states')
    sim.stop()
    with probe.lock:
        efforts = [list(m.effort) for m in box]
    assert stale not in efforts
    first_last = efforts.index(burst[-1])
    assert all(e == burst[-1] for e in efforts[first_last:first_last + 100]), 'an older command came back'
    out = sim.output()
    m = [line for line in out.splitlines() if 'stale/duplicate' in line]
    assert m and int(m[-1].split('stale/duplicate ')[1].split(',')[0]) >= 1, out[-2000:]


@pytest.mark.alone
@pytest.mark.timeout(150)
def test_realtime_bag_ends_at_the_signal_with_every_step_under_load(ros, tmp_path):
    from mcap.reader import make_reader
    bag = tmp_path / 'bag'
    rec_topics = set(itf_topics())
    sim_expect = [f'{t}={n + (itf.qualify(t) in rec_topics)}' for t, n in SIMULATOR_LISTENERS.items()]
    ctl_expect = [f'{t}={n + (itf.qualify(t) in rec_topics)}'
                  for t, n in CONTROLLER_LISTENERS.items()]
    with busy_loops(2):
        rec = ros.start('recorder', 'recorder', params={'bag': str(bag),
                                                        'stats_file': str(tmp_path / 's.json')})
        sim = ros.start('simulator', 'simulator', params={'mode': 'realtime',
                                                          'expected_subscribers': sim_expect})
        ctl = ros.start('controller', 'controller', params={'q_desired': [0.8, -0.05, 0.6],
                                                            'expected_subscribers': ctl_expect})
        from rrp3_sim.processes import wait_for
        assert wait_for(lambda: 'recorder: ' in rec.output() and 'messages written' in rec.output()
                        and 'stopped' not in sim.output(), 60), ros.logs()
        # Ctrl-C to all three at once, as `ros2 launch` does.
        for p in (sim, ctl, rec):
            p._signal(signal.SIGINT)
        codes = [p.proc.wait(timeout=80) for p in (sim, ctl, rec)]
    assert codes == [0, 0, 0], ros.logs()
    last = [line for line in sim.output().splitlines() if 'simulator: stopped at' in line][-1]
    steps = int(last.split(' after ')[1].split(' steps')[0])
    stamps = {}
    with open(next(bag.glob('*.mcap')), 'rb') as f:
        for _, channel, message in make_reader(f).iter_messages():
            stamps.setdefault(channel.topic, []).append(message.log_time)
    js = stamps[itf.qualify(itf.JOINT_STATES)]
    # Every state the simulator published from t = 0 on, up to the signal:
    # nothing lost at the start, in the middle or at the tail. What the
    # simulator published after the recorder's own signal is not written but
    # counted (after_stop) while the recorder drains; the drain ends once
    # every topic has reached the signal, so the simulator's very last state
    # (after its last step) may come after the recorder closed: then that
    # topic has reached the signal (after_stop >= 1) and only that one state
    # is neither written nor counted.
    import json
    assert js == [k * 1_000_000 for k in range(len(js))], (len(js), steps, js[:3], js[-3:])
    after = json.loads((tmp_path / 's.json').read_text())['after_stop']
    for topic in map(itf.qualify, (itf.JOINT_STATES, itf.CLOCK, itf.WRENCH, itf.EE_POSE)):
        got = stamps[topic]
        assert got == [k * 1_000_000 for k in range(len(got))], (topic, len(got), got[-3:])
        missing = steps + 1 - len(got) - after[topic]
        assert missing == 0 or (missing == 1 and after[topic] >= 1), (topic, after, steps)
        assert after[topic] <= 2, after     # its last state, and maybe the tail of the one before
    assert 'lag' in rec.output() and 'failed 0' in rec.output(), rec.output()[-2000:]


def itf_topics():
    from rrp3_sim.bag import SUITE_TOPICS
    return SUITE_TOPICS


# alone: four realtime nodes and a peer at once. Beside another multi-process
# test under with-load both were starved (a CI run: this one overran its 240 s,
# its neighbour's probe fell more than 30 s behind a 1 kHz stream). The four
# simulators step at 250 Hz: four at 1 kHz, behind real time under with-load,
# each ran flat out and starved the peer and the probe, which then heard
# fewer than 400 states in 60 s (a CI run, and once in two alone runs here).
@pytest.mark.alone
@pytest.mark.timeout(240)
@pytest.mark.parametrize('node', ['controller', 'simulator'])
def test_twenty_sigints_in_a_row_each_exit_cleanly(ros, node):
    """20 runs of the node, each stopped with SIGINT while it is busy with
    traffic, in batches of 4 beside a running peer."""
    probe = ros.probe()
    topic = '/controller/state' if node == 'controller' else itf.JOINT_STATES
    box = probe.listen(topic, ControllerState if node == 'controller' else JointState, depth=100)
    if node == 'controller':
        ros.start('peer', 'simulator', params={'mode': 'realtime'})
        params = {'expected_subscribers': ['']}
    else:
        ros.start('peer', 'controller')
        params = {'mode': 'realtime', 'rate': 250.0, 'expected_subscribers': ['']}
    for batch in range(5):
        procs = [ros.start(f'{node}{batch}_{i}', node, params=params) for i in range(4)]
        probe.wait_for(lambda: probe.node.count_publishers(topic) >= 4, 60, f'4 {node}s')
        n = len(box)
        probe.wait_for(lambda: len(box) > n + 400, 60, 'traffic from them')
        for p in procs:
            p._signal(signal.SIGINT)
        for p in procs:
            try:
                code = p.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                # Where it hangs: every thread's stack (SIGUSR1, rrp3_ros.lifecycle).
                p._signal(signal.SIGUSR1)
                time.sleep(1.0)
                pytest.fail(f'{p.name} still running 30 s after SIGINT; its log and stacks:\n'
                            + p.output()[-6000:])
            out = p.output()
            assert code == 0, out[-3000:]
            assert 'Traceback' not in out and 'Error' not in out, out[-3000:]
            assert f'[{node}]: {node}: ' in out and ('answered' in out or 'stopped at' in out), out[-2000:]
        probe.wait_for(lambda: probe.node.count_publishers(topic) == 0, 30, 'the batch gone')


def test_a_simulator_restarted_under_a_running_controller(ros):
    goal = np.array([0.8, -0.05, 0.6])
    q_a, q_b = np.array([0.0, -0.15, 0.0]), np.array([0.5, -0.2, -0.3])
    probe = ros.probe()
    states = probe.listen('/controller/state', ControllerState, depth=20000)
    ctl = ros.start('controller', 'controller', params={
        'controller': 'joint_inverse_dynamics', 'q_desired': goal.tolist(),
        'trajectory_duration': 1.0,
        'expected_subscribers': probe.expected_subscribers(CONTROLLER_LISTENERS)})
    first = ros.start('sim_a', 'simulator', params={'mode': 'lockstep', 'initial_positions': q_a})
    probe.wait_for(lambda: states and stamp_s(states[-1]) >= 1.5, 60, 'the first run at 1.5 s')
    assert first.stop() == 0
    n = len(states)
    ros.start('sim_b', 'simulator', params={'mode': 'lockstep', 'initial_positions': q_b})

    def second_run_at_1_5_s():
        t = [stamp_s(s) for s in states[n - 1:]]
        return any(b < a for a, b in zip(t, t[1:])) and t[-1] >= 1.5
    probe.wait_for(second_run_at_1_5_s, 60, 'the second run at 1.5 s')
    with probe.lock:
        got = list(states)
    t = np.array([stamp_s(s) for s in got])
    jump = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
    second = got[jump:]
    assert stamp_s(second[0]) == 0.0
    # The reference restarts from the measured state of the new run (q_b), not
    # the old run's quintic, and the integrators start afresh: tracked again.
    np.testing.assert_allclose(second[0].reference, q_b, atol=1e-12)
    np.testing.assert_allclose(second[0].measurement, q_b, atol=1e-12)
    assert np.max(np.abs([s.error for s in second])) < 1e-3
    np.testing.assert_allclose(second[-1].reference, goal, atol=1e-12)
    out = ctl.output()
    assert out.count('time jumped back') == 1, out[-3000:]
