"""Parity: for every shipped scenario the fast run's bag equals the lockstep ROS run's.

The ROS side is the `experiment` executable (recorder, controller and
simulator as three processes over Fast DDS, each run in a domain of its own);
the fast side is `experiment --fast`. Both bags are read with the `mcap`
library (not the project's reader) and compared topic by topic, message for
message: log time and every decoded field, floats bit for bit; their
metadata.yaml (counts, times, types, offered QoS) must be equal too.

To keep the suite short the scenarios are shortened (the same override on
both sides): each runs 0.2 s, or to 0.1 s past its first contact with the
wall (found by a fast run), so that the contact code is compared too.
Up to three ROS runs go at once (their start-up waits overlap).
"""
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from rrp3_sim import fast
from rrp3_sim.processes import executable
from rrp3_sim.scenario import load_scenario, shipped_scenarios

PARALLEL = 2          # the recorder's graph must list each publisher by the run's end
RUN_TIMEOUT_S = 240.0


def _content(x):
    """A decoded message as nested tuples; floats by their exact bits (hex)."""
    if isinstance(x, float):
        return x.hex()
    if x is None or isinstance(x, (int, str, bytes)):
        return x
    if isinstance(x, (list, tuple)):
        return tuple(_content(v) for v in x)
    slots = getattr(x, '__slots__', None)
    if slots is None:
        return tuple(_content(v) for v in x)        # array.array, numpy arrays
    return tuple((k, _content(getattr(x, k))) for k in slots)


def read_with_mcap(bag: Path) -> dict:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (f,) = bag.glob('*.mcap')
    out: dict = {}
    with open(f, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, _content(decoded)))
    return out


def shortened(tmp: Path, path: Path) -> Path:
    """The scenario cut to 0.2 s, or to 0.1 s past its first contact."""
    run = fast.simulate(load_scenario(path))
    contact = next((k for k, s in enumerate(run.states) if any(s.force)), None)
    doc = yaml.safe_load(path.read_text())
    doc['duration'] = 0.2 if contact is None else round(contact * 1e-3 + 0.1, 3)
    # The whole run within the recorder's reorder window (both sides): a
    # recorder lagging behind on one topic under load (three runs at once on
    # two cores) then still writes every message at its own stamp, not
    # clamped to a later log time (counted as late; checked below).
    doc['recorder'] = {**(doc.get('recorder') or {}), 'reorder_window': 60.0}
    p = tmp / path.name
    p.write_text(yaml.safe_dump(doc))
    return p


def _stop(proc: subprocess.Popen) -> None:
    """Ctrl-C first (the runner stops its nodes and closes the bag), then kill."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def run_ros(scenarios: list, tmp: Path) -> dict:
    """Each scenario as a ROS experiment (at most PARALLEL at once); name -> exit code."""
    env = dict(os.environ)
    env.pop('ROS_DOMAIN_ID', None)       # each run leases a domain of its own
    todo, running, codes = list(scenarios), {}, {}
    deadline = time.monotonic() + RUN_TIMEOUT_S
    try:
        while todo or running:
            while todo and len(running) < PARALLEL:
                s = todo.pop(0)
                log = open(tmp / f'{s.stem}.ros.log', 'wb')
                running[s.stem] = (subprocess.Popen(
                    [executable('experiment'), str(s), '--out', str(tmp / s.stem / 'ros'),
                     '--no-analysis'], env=env, stdout=log, stderr=subprocess.STDOUT,
                    stdin=subprocess.DEVNULL, start_new_session=True), log)
            for name, (proc, log) in list(running.items()):
                if proc.poll() is not None:
                    codes[name] = proc.returncode
                    log.close()
                    del running[name]
            if time.monotonic() > deadline:
                raise AssertionError(f'ROS runs {sorted(running)} not done within '
                                     f'{RUN_TIMEOUT_S:g} s')
            time.sleep(0.1)
    finally:
        for proc, log in running.values():
            _stop(proc)
            log.close()
    return codes


@pytest.mark.timeout(400)
def test_fast_bag_equals_ros_bag_for_every_shipped_scenario(tmp_path):
    scenarios = [shortened(tmp_path, p) for p in shipped_scenarios()]
    assert len(scenarios) >= 16          # issue 10's 12-16 included
    codes = run_ros(scenarios, tmp_path)
    failed = {k: c for k, c in codes.items() if c != 0}
    assert not failed, {k: (tmp_path / f'{k}.ros.log').read_text()[-3000:] for k in failed}
    problems = []
    for s in scenarios:
        out = tmp_path / s.stem
        m = fast.run(load_scenario(s), out / 'fast', figures=False)
        assert m['status'] == 'ok', (s.stem, m)
        ros, ours = read_with_mcap(out / 'ros' / 'bag'), read_with_mcap(out / 'fast' / 'bag')
        late = json.loads((out / 'ros' / 'recorder_stats.json').read_text())['late']
        if any(late.values()):
            problems.append(f'{s.stem}: the ROS recorder wrote late messages {late}')
        steps = round(yaml.safe_load(s.read_text())['duration'] * 1000)
        if {t: len(v) for t, v in ros.items()} != {t: steps + 1 for t in ros}:
            problems.append(f'{s.stem}: the ROS bag is incomplete: '
                            f'{ {t: len(v) for t, v in ros.items()} }, expected {steps + 1} each')
        meta = [yaml.safe_load((out / side / 'bag' / 'metadata.yaml').read_text())
                for side in ('ros', 'fast')]
        # A topic the ROS recorder could not learn the offered QoS of (the
        # graph lagged behind a short run; it warns and lists it): its QoS is
        # not compared, the rest of the metadata and every message are.
        unknown = json.loads((out / 'ros' / 'recorder_stats.json').read_text())['qos_unknown']
        if unknown:
            log = (out / 'ros' / 'logs' / 'recorder.log').read_text()
            if 'offered QoS unknown for ' + ', '.join(unknown) not in log:
                problems.append(f'{s.stem}: QoS unknown for {unknown} without the warning')
            print(f'{s.stem}: the ROS recorder did not learn the offered QoS of {unknown}')
            for side in meta:
                for t in side['rosbag2_bagfile_information']['topics_with_message_count']:
                    if t['topic_metadata']['name'] in unknown:
                        t['topic_metadata']['offered_qos_profiles'] = None
        if meta[0] != meta[1]:
            problems.append(f'{s.stem}: metadata.yaml differs: {meta[0]} (ROS) vs {meta[1]} (fast)')
        if set(ros) != set(ours):
            problems.append(f'{s.stem}: topics {sorted(ros)} (ROS) vs {sorted(ours)} (fast)')
        for topic in sorted(set(ros) & set(ours)):
            a, b = ros[topic], ours[topic]
            diff = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), None)
            if len(a) != len(b) or diff is not None:
                problems.append(f'{s.stem} {topic}: {len(a)} (ROS) vs {len(b)} (fast) messages; '
                                f'first difference at {diff}: '
                                f'{None if diff is None else (a[diff], b[diff])}')
    assert not problems, '\n'.join(problems)
