#!/usr/bin/env python3
"""Fast mode vs the lockstep ROS run, per shipped scenario; kernels vs Pinocchio.

    .venv/bin/python bench/bench_fast.py [--quick] [--duration S] [--skip-ros] [--keep DIR]
                                         [--ros-repeats N] [--other-arms | --scenario NAME ...]

(a) For every shipped scenario of the report (--other-arms: also the other
    arms' scenarios, the planar 2R and the 7-joint Panda; --scenario NAME:
    only those, by name or stem), in one run and interleaved (fast, ROS, fast, ROS):
    the lockstep ROS run (`rrp3_sim.experiment.run`: recorder, controller and
    simulator as three processes over Fast DDS, an isolated domain) and the
    fast mode (`rrp3_sim.fast.run`, one process). Steps/s of the ROS run =
    steps / (stamp of "reached end_time" - stamp of "controller answered;
    stepping") from the simulator's own log; of the fast run = steps / the
    wall time of its stepping and its bag (its `run` block), and without the
    bag (`write_bag=False`, what a sweep runs). The best of each side's two
    repeats (--ros-repeats: the ROS side's).
    Target: fast (with its bag) >= 10x ROS for every scenario (the 30x of an
    earlier issue was withdrawn: it needed a second, hand-written implementation
    of every law).
(b) Per-call inverse and forward dynamics of the fast path (the generated
    one-state kernels on lists of floats, as the plant and the laws call
    them; beside them the numpy API robot.inverse_dynamics/forward_dynamics)
    against Pinocchio's rnea and aba from Python, timed interleaved in this
    process: alternating repeats, the best of each. Target: <= Pinocchio's.
"""
from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import Pin, Verdicts, banner, fmt, table, urdf_text  # noqa: E402
from bench_loop import log_events  # noqa: E402

TARGET_RATIO = 10.0


def ros_steps_per_s(out: Path) -> float:
    ev = log_events((out / 'logs' / 'simulator.log').read_text(errors='replace'))
    t0 = next(t for t, _, m in ev if 'controller answered; stepping' in m)
    t1 = next(t for t, _, m in ev if m.startswith('reached end_time'))
    return None if t1 <= t0 else (_steps(out) / (t1 - t0))


def _steps(out: Path) -> int:
    doc = yaml.safe_load((out / 'scenario.yaml').read_text())
    return round(float(doc['duration']) * 1000)


def scenarios_table(tmp: Path, duration, skip_ros: bool, fast_repeats: int,
                    ros_repeats: int, paths: list) -> dict:
    from rrp3_sim import experiment, fast
    from rrp3_sim.scenario import load_scenario
    rows, out = [], {}
    for path in paths:
        src = path
        if duration is not None:
            doc = yaml.safe_load(path.read_text())
            doc['duration'] = duration
            src = tmp / path.name
            src.write_text(yaml.safe_dump(doc))
        sc = load_scenario(src)
        fast_bag, fast_nobag = [], []

        def fast_round(k):
            d = tmp / f'{path.stem}.fast{k}'
            fast_bag.append(fast.run(sc, d, figures=False)['run']['steps_per_s'])
            shutil.rmtree(d)
            fast_nobag.append(fast.run(sc, d, write_bag=False, figures=False)['run']['steps_per_s'])
            shutil.rmtree(d)
        ros_runs = []

        def ros_round(k):
            d = tmp / f'{path.stem}.ros{k}'
            experiment.run(sc, d, analysis=False, quiet=True)
            ros_runs.append(ros_steps_per_s(d))
        # Interleaved (fast, ROS, fast, ROS, ...): the best of each side's repeats.
        for k in range(max(fast_repeats, 0 if skip_ros else ros_repeats)):
            if k < fast_repeats:
                fast_round(k)
            if not skip_ros and k < ros_repeats:
                ros_round(k)
        ros = max((r for r in ros_runs if r is not None), default=None)
        fb, fn = max(fast_bag), max(fast_nobag)
        out[path.stem] = {'ros': ros, 'fast_bag': fb, 'fast': fn}
        rows.append([path.stem, fmt(ros), fmt(fb), fmt(fn),
                     '-' if ros is None else f'{fb / ros:.1f}x',
                     '-' if ros is None else f'{fn / ros:.1f}x'])
        print(f'  {path.stem}: ROS {fmt(ros)}, fast {fmt(fb)} (bag) / {fmt(fn)} (no bag) steps/s',
              flush=True)
    table(['scenario', 'ROS steps/s', 'fast+bag', 'fast, no bag', 'ratio (bag)', 'ratio (no bag)'],
          rows, '(a) lockstep steps/s, ROS (3 processes, DDS, recorder) vs fast (one process)')
    return out


def kernels_table(robot, repeats: int) -> dict:
    text, _ = urdf_text(robot)
    peer = Pin(robot, text)
    pin, model, data = peer.pin, peer.model, peer.data
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper)
    qd, qdd = rng.normal(size=3), rng.normal(size=3)
    ql, qdl, qddl = q.tolist(), qd.tolist(), qdd.tolist()
    ne, fd = robot.kernel('newton_euler'), robot.kernel('forward_dynamics')
    np.testing.assert_allclose(ne(ql, qdl, qddl), pin.rnea(model, data, q, qd, qdd), rtol=1e-9)
    np.testing.assert_allclose(fd(ql, qdl, qddl), pin.aba(model, data, q, qd, qdd), rtol=1e-9)
    calls = {
        'ID fast path (kernel, lists)': lambda: ne(ql, qdl, qddl),
        'ID pin.rnea': lambda: pin.rnea(model, data, q, qd, qdd),
        'ID robot.inverse_dynamics (numpy)': lambda: robot.inverse_dynamics(q, qd, qdd),
        'FD fast path (kernel, lists)': lambda: fd(ql, qdl, qddl),
        'FD pin.aba': lambda: pin.aba(model, data, q, qd, qdd),
        'FD robot.forward_dynamics (numpy)': lambda: robot.forward_dynamics(q, qd, qdd),
    }
    number = 2000                 # short timings, many alternations: load hits both alike
    best = {k: float('inf') for k in calls}
    for _ in range(repeats):                      # alternating repeats, the best of each
        for k, f in calls.items():
            best[k] = min(best[k], timeit.timeit(f, number=number) / number)
    us = {k: v * 1e6 for k, v in best.items()}
    rows = [[k, fmt(v), f'{v / us["ID pin.rnea" if k.startswith("ID") else "FD pin.aba"]:.2f}x']
            for k, v in us.items()]
    table(['call (one state)', 'us', 'vs Pinocchio'], rows,
          f'(b) per call, interleaved ({repeats} alternating repeats of {number:,}, best of each; '
          f'pinocchio {peer.version})')
    return us


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='1 s scenarios, fewer repeats')
    ap.add_argument('--duration', type=float, help='run every scenario this long [s sim]')
    ap.add_argument('--skip-ros', action='store_true', help='fast mode only')
    ap.add_argument('--keep', type=Path, help='keep the runs in this directory')
    ap.add_argument('--ros-repeats', type=int, default=2,
                    help='ROS runs per scenario, interleaved with the fast ones; the best '
                    'counts, as for the fast side (default 2)')
    ap.add_argument('--other-arms', action='store_true',
                    help="also the other arms' scenarios (planar 2R, Panda)")
    ap.add_argument('--scenario', action='append', default=[], metavar='NAME',
                    help='only this scenario (name or stem; repeatable)')
    args = ap.parse_args()
    from rrp3_sim.scenario import find_scenario, other_arm_scenarios, shipped_scenarios
    paths = ([find_scenario(s) for s in args.scenario] if args.scenario else
             shipped_scenarios() + (other_arm_scenarios() if args.other_arms else []))
    banner('bench_fast: fast mode vs lockstep ROS; per-call dynamics vs Pinocchio')
    from rrp3_description import load_robot
    robot = load_robot()
    duration = args.duration or (1.0 if args.quick else None)
    v = Verdicts()
    us = kernels_table(robot, 30 if args.quick else 150)
    v.check('(b) ID per call, fast path / pin.rnea', us['ID fast path (kernel, lists)'] /
            us['ID pin.rnea'], 1.0, 'x', False)
    v.check('(b) FD per call, fast path / pin.aba', us['FD fast path (kernel, lists)'] /
            us['FD pin.aba'], 1.0, 'x', False)
    tmp = args.keep or Path(tempfile.mkdtemp(prefix='bench_fast_'))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        res = scenarios_table(tmp, duration, args.skip_ros, 2, args.ros_repeats, paths)
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)
    for name, r in res.items():
        if r['ros'] is not None:
            v.check(f'(a) {name}: fast (with bag) / ROS steps/s', r['fast_bag'] / r['ros'],
                    TARGET_RATIO, 'x', True)
    v.print()
    return 0


if __name__ == '__main__':
    sys.exit(main())
