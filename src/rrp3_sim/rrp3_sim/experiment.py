"""The experiment runner: one scenario, end to end, into a directory.

    experiment SCENARIO [--out DIR] [--storage mcap|sqlite3] [--overwrite] [--no-analysis] [--fast]
               [--view [--view-port N]]

SCENARIO is a scenario file, or a shipped scenario's name or file stem
(`experiment --list`).

Starts the recorder, the controller and the simulator as separate processes
(the executables users run), in an isolated ROS 2 domain unless the caller's
environment sets ROS_DOMAIN_ID; tells the simulator and the controller which
subscribers to expect (expected_subscribers: the controller, the recorder and
this runner's clock watch), so that the run starts only once all of them are
matched and the bag holds it from t = 0; runs the scenario to its duration in
simulation time (lockstep by default, so a rerun gives the same
bag); stops everything, with no orphans even on Ctrl-C; then analyses the bag.

DIR holds: bag/ (rosbag2, MCAP unless --storage or the scenario's recorder
section says sqlite3), params/ (the resolved parameters of each
node, as params files), logs/, recorder_stats.json, simulator_status.json,
metrics.json (with the run's status and reason), figures/.

--view also starts the viewer (a Foxglove WebSocket server, ws://127.0.0.1:8765
or --view-port N) once the run has started, so that it never takes part in the
start guarantee; it only listens, so the run's messages are the same. For a
run slow enough to watch, set the scenario's simulator.real_time_factor: 1.0.

--fast runs the same lockstep run in this one process without middleware
(rrp3_sim.fast): the nodes' stepping code, the same bag, metrics and figures.

Exit status (rrp3_sim.outcome): 0 done (status ok), 2 a bad scenario or a
failed run (status failed, when DIR was made), 3 the plant's integration
diverged (status diverged: the run is analysed up to its last finite state),
130 interrupted. metrics.json says the same in ``status`` and ``reason``.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Optional

from rrp3_ros.lifecycle import stop_with_parent

from rrp3_ros.background import BackgroundNode
from . import outcome
from .fast import FastRunError
from .processes import ProcessGroup, executable, isolated_env
from .bag import STORAGES
from .scenario import (Scenario, ScenarioError, empty_output_dir, find_scenario, load_scenario,
                       other_arm_scenarios, params_file, scenario_name, shipped_scenarios)

CONNECT_TIMEOUT_S = 60.0
#: Where the simulator writes how its run ended (its status_file parameter).
SIM_STATUS_FILE = 'simulator_status.json'
#: The simulator's parameters that name its robot, which the viewer takes too
#: (it draws the simulated arm).
VIEWER_ROBOT = ('robot_description', 'robot_description_file', 'tip_link', 'check_inertia')


class ExperimentError(RuntimeError):
    """The experiment could not run to its end; the message says why."""


def _say(msg: str) -> None:
    print(f'[experiment] {msg}', flush=True)


def _check_port_free(port: int) -> None:
    """ExperimentError before anything starts when the viewer's port is taken."""
    import socket
    if port == 0:
        return
    with socket.socket() as s:
        try:
            s.bind(('127.0.0.1', port))
        except OSError as e:
            raise ExperimentError(f'--view-port {port}: cannot serve there ({e.strerror}); '
                                  'pick another with --view-port N') from None


class ClockWatch(BackgroundNode):
    """Follows /clock in the run's domain (and sees its graph)."""

    def __init__(self, domain_id: int) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        from rrp3_ros import interfaces as itf

        super().__init__('experiment', domain_id)
        self.t = -1.0
        self.node.create_subscription(Clock, itf.CLOCK, self._on_clock,
                                      QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))

    def _on_clock(self, msg) -> None:
        self.t = msg.clock.sec + msg.clock.nanosec * 1e-9


def expected_subscribers(scenario: Scenario) -> tuple[list[str], list[str]]:
    """expected_subscribers of the simulator and of the controller in a run:
    who listens to each of their topics (the start guarantee, README
    "Lockstep protocol")."""
    from rrp3_controllers.laws import LAWS
    from rrp3_ros import interfaces as itf
    rec = set(scenario.record)

    def n(topic, others):
        return f'{topic}={others + (itf.qualify(topic) in rec)}'
    force = int(LAWS[scenario.law].needs_force)
    sim = [n(itf.JOINT_STATES, 1), n(itf.WRENCH, force), n(itf.EE_POSE, 0),
           n(itf.CLOCK, 2)]                 # the controller (use_sim_time) and ClockWatch
    ctl = [n(itf.EFFORT_COMMANDS, 1), n(itf.CONTROLLER_STATE_TOPIC, 0)]
    return sim, ctl


def run(scenario: Scenario, out: Path, overwrite: bool = False, analysis: bool = True,
        quiet: bool = False, storage: Optional[str] = None, figures: bool = True,
        view_port: Optional[int] = None) -> dict:
    """Run one scenario into out; returns the run's ``status`` and ``reason``
    (rrp3_sim.outcome: OK or DIVERGED), the recorder's ``stats`` and the
    ``metrics`` (as in metrics.json, which holds the status too).

    storage (mcap or sqlite3), when given, overrides the scenario's recorder
    section. view_port, when given, attaches a viewer serving on that port (0:
    any free one). Raises ExperimentError when the run fails (after writing
    metrics.json with status failed and the reason).
    """
    out = empty_output_dir(out, overwrite, ExperimentError)
    try:
        return _run(scenario, out, analysis, quiet, storage, figures, view_port)
    except ExperimentError as e:
        _write_metrics(out, outcome.with_status(_head(scenario), outcome.FAILED, str(e)))
        raise


def _head(scenario: Scenario) -> dict:
    return {'scenario': scenario.name, 'description': scenario.description}


def _write_metrics(out: Path, m: dict) -> None:
    (out / 'metrics.json').write_text(json.dumps(m, indent=2))


def _run(scenario: Scenario, out: Path, analysis: bool, quiet: bool, storage: Optional[str],
         figures: bool, view_port: Optional[int]) -> dict:
    say = (lambda m: None) if quiet else _say
    (out / 'params').mkdir(parents=True, exist_ok=True)
    sim_expected, ctl_expected = expected_subscribers(scenario)
    status_path = out / SIM_STATUS_FILE
    sim_params = {**scenario.simulator, 'end_time': scenario.duration,
                  'expected_subscribers': sim_expected, 'status_file': str(status_path)}
    files = {
        'simulator': (sim_params, 'simulator'),
        'controller': ({**scenario.controller, 'expected_subscribers': ctl_expected},
                       'controller'),
        'recorder': ({**scenario.recorder, **({'storage': storage} if storage else {}),
                      'bag': str(out / 'bag'), 'topics': list(scenario.record),
                      'stats_file': str(out / 'recorder_stats.json')}, 'recorder'),
    }
    if view_port is not None:
        _check_port_free(view_port)
        files['viewer'] = ({'port': view_port, **{k: scenario.simulator[k] for k in VIEWER_ROBOT
                                                  if k in scenario.simulator}}, 'viewer')
    for name, (params, _) in files.items():
        (out / 'params' / f'{name}.yaml').write_text(params_file(params))
    (out / 'scenario.yaml').write_text(scenario.path.read_text())

    env, lease = isolated_env()
    say(f'{scenario.name}: {scenario.description or scenario.law} '
        f'({scenario.duration:g} s, ROS_DOMAIN_ID={env["ROS_DOMAIN_ID"]}, '
        f'discovery {env["ROS_AUTOMATIC_DISCOVERY_RANGE"]})')
    group = ProcessGroup(env, out / 'logs')
    watch = None
    t0 = time.monotonic()
    try:
        watch = ClockWatch(int(env['ROS_DOMAIN_ID']))
        procs = {}

        def start(name):
            procs[name] = group.start(name, [executable(name), '--ros-args', '--params-file',
                                             str(out / 'params' / f'{name}.yaml')])
        # All at once: the simulator and the controller wait for their
        # expected subscribers before the first state and the first answer.
        for name in ('recorder', 'controller', 'simulator'):
            start(name)
        say('waiting for the nodes to match (expected_subscribers) and the first answered state')
        sim = procs['simulator']
        last = time.monotonic()
        while sim.alive():
            if view_port is not None and 'viewer' not in procs and watch.t >= 0.0:
                # Only now: a viewer counted by no expected_subscribers must not
                # be matched before the run's own listeners are.
                start('viewer')
                say('viewer attached: ' + (f'ws://127.0.0.1:{view_port}' if view_port else
                                           'its port is in logs/viewer.log'))
            for name in ('controller', 'recorder', 'viewer'):
                if name not in procs:
                    continue
                if not procs[name].alive():
                    raise ExperimentError(f'{name} exited early (code {procs[name].proc.returncode}):\n'
                                          + procs[name].output()[-2000:])
            now = time.monotonic()
            if watch.t < 0.0 and now - t0 > CONNECT_TIMEOUT_S:
                raise ExperimentError(f'no /clock from the simulator within {CONNECT_TIMEOUT_S:g} s; '
                                      f'see {out / "logs"}')
            if now - last >= 1.0:
                last = now
                if watch.t >= 0.0:
                    say(f't = {watch.t:6.2f} / {scenario.duration:g} s sim ({now - t0:5.1f} s wall)')
                else:
                    say(f'simulator starting, no /clock yet ({now - t0:5.1f} s wall)')
            time.sleep(0.05)
        # The simulator's outcome: its exit status, the reason from its status file.
        status, reason = outcome.OK, ''
        if sim.proc.returncode == outcome.EXIT_DIVERGED:
            said = outcome.read_status(status_path) or {}
            status = outcome.DIVERGED
            reason = said.get('reason') or (f'the simulator exited with status '
                                            f'{outcome.EXIT_DIVERGED} (diverged)')
            say(f'the plant diverged (last finite state at t = {said.get("t_s", float("nan")):.3f} s): '
                f'{reason}')
        elif sim.proc.returncode != 0:
            raise ExperimentError(f'simulator exited with code {sim.proc.returncode}:\n'
                                  + sim.output()[-2000:])
        codes = group.stop_all()
        # The simulator's exit status is its outcome, taken above; the others' must be clean.
        bad = {k: c for k, c in codes.items() if k != 'simulator' and c not in (0, -2)}
        if bad:
            raise ExperimentError(f'nodes exited with errors {bad}; see {out / "logs"}')
    finally:
        # The nodes first (they flush to live readers, and a hang in closing
        # our own node can then never leave them running), our clock watch next.
        group.stop_all()
        if watch is not None:
            watch.close()
        if lease is not None:
            lease.release()
    stats_path = out / 'recorder_stats.json'
    if not stats_path.exists():
        raise ExperimentError(f'the recorder wrote no stats; see {out / "logs" / "recorder.log"}')
    stats = json.loads(stats_path.read_text())
    say(f'recorded {sum(stats["written"].values())} messages in {time.monotonic() - t0:.1f} s '
        f'(lost {stats["lost"]}) -> {out / "bag"}')
    m = _head(scenario)
    if analysis:
        from .analysis.report import analyze_run
        m = analyze_run(out, scenario, figures)
    m = outcome.with_status(m, status, reason)
    _write_metrics(out, m)
    if analysis:
        say(f'status {status}; metrics{" and figures" if figures else ""} in {out}')
    return {'status': status, 'reason': reason, 'stats': stats, 'metrics': m}


def _viewer_port(given: Optional[int]) -> int:
    """--view-port, else the viewer's default port (its defaults file)."""
    if given is not None:
        if not 0 <= given <= 65535:
            raise ExperimentError(f'--view-port {given}: expected 0..65535')
        return given
    from .settings import viewer_schema
    return int(viewer_schema().defaults()['port'])


def parser() -> argparse.ArgumentParser:
    """The command line of `experiment`."""
    ap = argparse.ArgumentParser(prog='experiment', description=__doc__.split('\n\n')[0],
                                 epilog='Shipped scenarios: ros2 pkg prefix rrp3_sim, then '
                                 'share/rrp3_sim/config/scenarios/ (or `experiment --list`).')
    ap.add_argument('scenario', nargs='?',
                    help='scenario YAML file, or a shipped scenario\'s name or file stem')
    ap.add_argument('--out', type=Path, help='output directory (default: runs/<time>/<name>)')
    ap.add_argument('--storage', choices=tuple(STORAGES),
                    help='bag storage (default: the scenario\'s recorder.storage, else mcap)')
    ap.add_argument('--overwrite', action='store_true', help='replace an existing output directory')
    ap.add_argument('--no-analysis', action='store_true', help='record only')
    ap.add_argument('--no-figures', action='store_true',
                    help='metrics.json without any image: no PNG figures (~2 s), '
                         'no animation (figures/arm.gif, ~1 s)')
    ap.add_argument('--fast', action='store_true',
                    help='run in this process without middleware (rrp3_sim.fast): the same '
                    'bag as the lockstep ROS run, many times faster')
    ap.add_argument('--view', action='store_true',
                    help='attach a viewer: a Foxglove WebSocket server for the run (README, '
                    '"Live view"); with simulator.real_time_factor: 1.0 in the scenario the run '
                    'goes at a watchable pace, deterministic as ever')
    ap.add_argument('--view-port', type=int, default=None, metavar='N',
                    help='the viewer\'s port (default: its parameter\'s, 8765); implies --view')
    ap.add_argument('--list', action='store_true', help='list the shipped scenarios and exit')
    return ap


def main(argv=None) -> int:
    # Ctrl-C / SIGINT stops the run (KeyboardInterrupt below) also when this
    # process inherited SIGINT ignored (started as a background job of a shell).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    ap = parser()
    args = ap.parse_args(argv)
    if args.list:
        rows = [(scenario_name(p), p.stem, str(p))
                for p in shipped_scenarios() + other_arm_scenarios()]
        w = [max(len(r[i]) for r in rows + [('NAME', 'STEM', '')]) for i in range(2)]
        for r in [('NAME', 'STEM', 'FILE')] + rows:
            print(f'{r[0]:<{w[0]}}  {r[1]:<{w[1]}}  {r[2]}')
        return 0
    if not args.scenario:
        ap.error('a scenario is required (see --list)')
    try:
        stop_with_parent(signal.SIGINT)     # started by a sweep worker: stop with it
        view_port = None
        if args.view or args.view_port is not None:
            if args.fast:
                ap.error('--view watches a ROS run; --fast has no nodes to watch')
            view_port = _viewer_port(args.view_port)
        scenario = load_scenario(find_scenario(args.scenario))
        out = args.out or Path('runs') / datetime.now().strftime('%Y%m%d_%H%M%S') / scenario.name
        if args.fast:
            if args.no_analysis:
                ap.error('--fast always analyses (its metrics come from the run in memory)')
            from . import fast
            m = fast.run(scenario, out, overwrite=args.overwrite, say=_say, storage=args.storage,
                         figures=not args.no_figures)
            from .analysis.report import summary_lines
            _say(f'status {m["status"]}; metrics{"" if args.no_figures else " and figures"} '
                 f'in {out}')
            print('\n'.join(summary_lines(m)))
        else:
            m = run(scenario, out, args.overwrite, not args.no_analysis, storage=args.storage,
                    figures=not args.no_figures, view_port=view_port)
        if m['status'] != outcome.OK:
            print(f'[experiment] {m["status"]}: {m["reason"]}', file=sys.stderr)
        return outcome.exit_code(m['status'])
    except (ScenarioError, ExperimentError, FastRunError) as e:
        print(f'[experiment] error: {e}', file=sys.stderr)
        return outcome.EXIT_FAILED
    except KeyboardInterrupt:
        print('[experiment] interrupted: ' + ('the fast run writes its bag and metrics at its end, '
                                              'so there are none' if args.fast else
                                              'nodes stopped, the bag is closed'), file=sys.stderr)
        return outcome.EXIT_INTERRUPTED


if __name__ == '__main__':
    sys.exit(main())
