"""The experiment runner end to end: real processes, real bags, read back twice."""
import json
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import pytest
import yaml

from rrp3_sim.processes import executable
from rrp3_sim.scenario import shipped_scenarios

SCENARIO = next(p for p in shipped_scenarios() if p.stem.endswith('joint_pd_gravity'))


def short_scenario(tmp_path: Path, duration: float = 1.5) -> Path:
    doc = yaml.safe_load(SCENARIO.read_text())
    doc['duration'] = duration
    p = tmp_path / 'short.yaml'
    p.write_text(yaml.safe_dump(doc))
    return p


def run_experiment(ros, scenario: Path, out: Path, timeout: float = 120.0):
    return subprocess.run([executable('experiment'), str(scenario), '--out', str(out)],
                          env=ros.env, capture_output=True, text=True, timeout=timeout)


def children_of(out: Path) -> list[int]:
    """PIDs of live processes whose command line names the run's directory."""
    pids = []
    for d in Path('/proc').iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / 'cmdline').read_bytes().replace(b'\0', b' ').decode(errors='replace')
            state = (d / 'stat').read_text().split()[2]
        except OSError:
            continue
        if str(out) in cmd and state != 'Z':
            pids.append(int(d.name))
    return pids


def read_mcap(bag: Path) -> dict:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    counts: dict = {}
    (f,) = bag.glob('*.mcap')
    with open(f, 'rb') as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == '/joint_states':
                assert len(decoded.position) == 3
    return counts


@pytest.mark.timeout(150)
def test_scenario_end_to_end_bag_read_by_rosbags_and_mcap(ros, tmp_path):
    from rrp3_sim.bag import read_bag
    out = tmp_path / 'run'
    r = run_experiment(ros, short_scenario(tmp_path), out)
    assert r.returncode == 0, r.stdout + r.stderr
    # progress once a second while it ran (sim time, or that the simulator is still starting)
    assert re.search(r'^\[experiment\] (t = +[\d.]+ / 1.5 s sim|simulator starting, no /clock yet) '
                     r'\( *[\d.]+ s wall\)$', r.stdout, re.M), r.stdout
    stats = json.loads((out / 'recorder_stats.json').read_text())
    assert stats['lost'] == 0
    assert stats['received'] == {k: v + stats['duplicates_skipped'][k] for k, v in stats['written'].items()}
    bag = read_bag(out / 'bag')
    counts = {t: len(m) for t, m in bag.topics.items()}
    assert counts == stats['written']
    assert read_mcap(out / 'bag') == stats['written']
    # Every step is there: 1.5 s at 1 kHz is states 0..1500, in order, log time = sim time.
    js = bag.topics['/joint_states']
    assert [t for t, _ in js] == [k * 1_000_000 for k in range(1501)]
    assert all(t == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for t, m in js)
    metrics = json.loads((out / 'metrics.json').read_text())
    assert metrics['messages']['/joint_states'] == 1501
    for fig in metrics['figures']:
        png = out / 'figures' / fig
        assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n' and png.stat().st_size > 10_000
    for name in ('simulator', 'controller', 'recorder'):
        assert (out / 'params' / f'{name}.yaml').exists()
    assert children_of(out) == []


def raw_messages(bag: Path) -> dict:
    """topic -> [(log time, CDR bytes)]: the content, bit for bit."""
    from rosbags.rosbag2 import Reader
    out: dict = {}
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, bytes(raw)))
    return out


@pytest.mark.timeout(150)
def test_rerun_gives_identical_message_content(ros, tmp_path):
    scen = short_scenario(tmp_path, 1.0)
    bags = []
    for k in range(2):
        out = tmp_path / f'run{k}'
        r = run_experiment(ros, scen, out)
        assert r.returncode == 0, r.stdout + r.stderr
        bags.append(raw_messages(out / 'bag'))
    a, b = bags
    assert set(a) == set(b) and len(a) == 6
    for topic in a:
        assert len(a[topic]) == 1001, topic
        assert a[topic] == b[topic], topic


@pytest.mark.timeout(120)
def test_sigint_mid_run_leaves_a_readable_bag_and_no_orphans(ros, tmp_path):
    from rrp3_sim.bag import read_bag
    out = tmp_path / 'run'
    proc = subprocess.Popen([executable('experiment'), str(short_scenario(tmp_path, 60.0)),
                             '--out', str(out), '--no-analysis'], env=ros.env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        # Wait until it is well into the run: stepping (discovery can take a
        # few seconds on a busy machine), then one more second.
        sim_log = out / 'logs' / 'simulator.log'
        end = time.monotonic() + 60
        while time.monotonic() < end and proc.poll() is None and not (
                sim_log.exists() and 'stepping' in sim_log.read_text(errors='replace')):
            time.sleep(0.1)
        time.sleep(1.0)
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGINT)
        try:
            output, _ = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired as e:
            logs = '\n'.join(f'--- {f.name}\n{f.read_text(errors="replace")[-1500:]}'
                             for f in sorted((out / 'logs').glob('*.log')))
            raise AssertionError(f'the runner did not stop within 60 s of SIGINT:\n{e.output}\n'
                                 f'{logs}') from None
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        for pid in children_of(out):          # never leave a run behind in the domain
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 130, output
    assert 'interrupted' in output
    bag = read_bag(out / 'bag')
    js = bag.topics['/joint_states']
    assert len(js) > 100
    # Contiguous up to the signal: nothing missing in the middle.
    assert [t for t, _ in js] == [k * 1_000_000 for k in range(len(js))]
    deadline = time.monotonic() + 10
    while children_of(out) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert children_of(out) == []


def test_bad_scenario_gives_a_clear_error(ros, tmp_path):
    doc = yaml.safe_load(SCENARIO.read_text())
    doc['controller']['kp'] = [1.0, -2.0, 3.0]
    bad = tmp_path / 'bad.yaml'
    bad.write_text(yaml.safe_dump(doc))
    r = run_experiment(ros, bad, tmp_path / 'out', timeout=60)
    assert r.returncode == 2
    assert str(bad) in r.stderr and 'kp must be >= 0' in r.stderr
    assert 'Traceback' not in r.stderr


def test_corrupt_or_missing_bag_gives_a_clear_error(ros, tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'metadata.yaml').write_text('rosbag2_bagfile_information: {version: 9, storage_identifier: mcap}\n')
    (bag / 'bag.mcap').write_bytes(b'\x89MCAP0\r\n' + os.urandom(200))
    for path in (bag, tmp_path / 'nothing'):
        r = subprocess.run([executable('analyze'), str(path)], env=ros.env, capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 2, r.stdout + r.stderr
        assert r.stderr.startswith('analyze: error:') and str(path) in r.stderr
        assert 'Traceback' not in r.stderr
