"""Two arms in one ROS graph (issue 22): each a simulator, a controller and a
recorder started in its own namespace (``-r __ns:=/arm1``, ``/arm2``), side
by side in one domain, in lockstep, with different targets and end times.
Real executables over Fast DDS; the run's end is the simulators' exit status
and status files; the bags are read back with an independent reader (mcap)."""
import json

import numpy as np
import pytest

from rrp3_ros import interfaces as itf
from rrp3_sim import outcome

#: Per arm: its target and its run's length (different, so that a message of
#: one arm counted by the other shows in the counts).
ARMS = {'/arm1': {'q_desired': [0.8, -0.05, 0.6], 'end_time': 2.0},
        '/arm2': {'q_desired': [-0.6, -0.2, -0.4], 'end_time': 2.5}}
STEP_S = 0.001


def _bag(path):
    """{topic: [(log time ns, decoded message)]} of an MCAP bag (mcap's reader)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    out = {}
    with open(next(path.glob('*.mcap')), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for channel in reader.get_summary().channels.values():
            out.setdefault(channel.topic, [])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            out[channel.topic].append((message.log_time, decoded))
    return out


def _start_arm(ros, tmp_path, ns):
    """The recorder, the simulator and the controller of one arm, in namespace ns.
    The expected_subscribers are relative names: the node's own publishers in
    whatever namespace it runs; the recorder records the suite's topics of its
    namespace (its default topic list, relative)."""
    name = ns.strip('/')
    where = ('-r', f'__ns:={ns}')
    rec = ros.start(f'{name}_recorder', 'recorder', *where, params={
        'bag': str(tmp_path / name / 'bag'), 'stats_file': str(tmp_path / f'{name}_stats.json')})
    sim = ros.start(f'{name}_simulator', 'simulator', *where, params={
        'mode': 'lockstep', 'end_time': ARMS[ns]['end_time'],
        'status_file': str(tmp_path / f'{name}_status.json'),
        # the controller and the recorder; the controller follows <ns>/clock (use_sim_time)
        'expected_subscribers': [f'{itf.JOINT_STATES}=2', f'{itf.CLOCK}=2',
                                 f'{itf.WRENCH}=1', f'{itf.EE_POSE}=1']})
    ctl = ros.start(f'{name}_controller', 'controller', *where, params={
        'controller': 'joint_inverse_dynamics', 'q_desired': ARMS[ns]['q_desired'],
        'trajectory_duration': 1.0,
        'expected_subscribers': [f'{itf.EFFORT_COMMANDS}=2', f'{itf.CONTROLLER_STATE_TOPIC}=1']})
    return rec, sim, ctl


@pytest.mark.alone
@pytest.mark.timeout(240)
def test_two_arms_in_their_namespaces_each_reach_their_target_without_crosstalk(ros, tmp_path):
    probe = ros.probe()          # on the graph from the start: it sees every node come
    arms = {ns: _start_arm(ros, tmp_path, ns) for ns in ARMS}
    # The run's end: each simulator exits at its end_time, status ok.
    for ns, (rec, sim, ctl) in arms.items():
        assert sim.proc.wait(timeout=180) == 0, ros.logs()
        status = outcome.read_status(tmp_path / f'{ns.strip("/")}_status.json')
        assert status['status'] == outcome.OK, status
    # The graph while the controllers and recorders still run: each arm's
    # clock and states are followed by its own controller and recorder only,
    # its commands by its own recorder, and nobody is on the root names.
    expected = {}
    for ns in ARMS:
        expected[itf.qualify(itf.CLOCK, ns)] = [f'{ns}/controller', f'{ns}/recorder']
        expected[itf.qualify(itf.JOINT_STATES, ns)] = [f'{ns}/controller', f'{ns}/recorder']
        expected[itf.qualify(itf.EFFORT_COMMANDS, ns)] = [f'{ns}/recorder']    # its simulator is gone

    def subscribers(topic):
        return sorted(f'{i.node_namespace.rstrip("/")}/{i.node_name}'
                      for i in probe.node.get_subscriptions_info_by_topic(topic))
    # (the graph as the probe discovers it: it may lag behind the messages)
    seen = {}

    def graph_is_expected():
        seen.update({t: subscribers(t) for t in expected})
        return seen == expected
    try:
        probe.wait_for(graph_is_expected, 60, 'the expected subscriptions on the graph')
    except AssertionError as e:
        raise AssertionError(f'{e}: {seen}, expected {expected}') from None
    root = {t: probe.node.count_publishers(t) + probe.node.count_subscribers(t)
            for t in itf.SUITE_TOPICS}
    assert root == {t: 0 for t in itf.SUITE_TOPICS}, root
    for ns, (rec, sim, ctl) in arms.items():
        assert ctl.stop() == 0 and rec.stop(busy_max_s=60.0) == 0, ros.logs()

    for ns, (rec, sim, ctl) in arms.items():
        name = ns.strip('/')
        status = outcome.read_status(tmp_path / f'{name}_status.json')
        steps = int(status['steps'])
        assert steps == round(ARMS[ns]['end_time'] / STEP_S), status
        bag = _bag(tmp_path / name / 'bag')
        # Only this namespace's topics: the suite's, qualified in ns.
        assert set(bag) == set(itf.suite_topics(ns)), sorted(bag)
        js = bag[itf.qualify(itf.JOINT_STATES, ns)]
        # One state per step from t = 0 (state 0 included), each once: no state
        # of the other arm (whose run is longer or shorter) in between.
        assert [t for t, _ in js] == [k * 1_000_000 for k in range(steps + 1)], (ns, len(js))
        # As many of every other topic (the controller answers each state,
        # the last one too), each stamped with a state of this arm's run.
        for rel in itf.SUITE_TYPES:
            got = bag[itf.qualify(rel, ns)]
            assert len(got) == steps + 1, (ns, rel, len(got))
            assert got[-1][0] == steps * 1_000_000, (ns, rel, got[-1][0])
        stats = json.loads((tmp_path / f'{name}_stats.json').read_text())
        assert set(stats['received']) == set(itf.suite_topics(ns)) and stats['lost'] == 0, stats
        # Each arm at its own target (and far from the other's).
        q_end = np.array(js[-1][1].position)
        mine = np.array(ARMS[ns]['q_desired'])
        other = np.array(next(a['q_desired'] for n, a in ARMS.items() if n != ns))
        assert np.max(np.abs(q_end - mine)) < 1e-3, (ns, q_end.tolist())
        assert np.max(np.abs(q_end - other)) > 0.5, (ns, q_end.tolist())


@pytest.mark.timeout(60)
def test_a_recorder_given_an_invalid_topic_name_says_why_and_writes_no_bag(ros, tmp_path):
    rec = ros.start('recorder', 'recorder', '-r', '__ns:=/arm1', params={
        'bag': str(tmp_path / 'bag'), 'topics': ['joint_states', 'bad name']})
    assert rec.proc.wait(timeout=50) == outcome.EXIT_FAILED, rec.output()
    assert "topics: 'bad name' is not a valid topic name" in rec.output(), rec.output()
    assert not (tmp_path / 'bag').exists()
