#!/usr/bin/env python3
"""Sweep throughput on Dask: the same sweep with 1 and with 2 local workers.

    .venv/bin/python bench/bench_sweep.py [--runs 1000] [--rounds 2] [--ros] [--duration S] [--batch N]

The sweep: the first shipped scenario with `--duration` seconds of simulation,
over `--runs` random initial positions of joint 1 (one random key, seeded), so
every run is a real, different run. Each round runs it with 1 worker, then
with 2 (alternating, so that the machine's load hits both alike), each into a
fresh directory through rrp3_sim.sweep.run_sweep (cluster start-up included:
what a user waits for); the best wall time of each is kept.

Parallel efficiency = T(1 worker) / (2 T(2 workers)); target >= 85 %.
Fast mode by default (needs rrp3_sim.fast); --ros runs each as a full ROS
experiment (three processes per run: on 2 cores, 2 workers oversubscribe).
"""
from __future__ import annotations

import argparse
import io
import os
import sys
import tempfile
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import Verdicts, banner, fmt, table  # noqa: E402

TARGET_EFFICIENCY = 0.85


def sweep_file(d: Path, runs: int, duration: float) -> Path:
    from rrp3_sim.scenario import shipped_scenarios
    p = d / 'bench_sweep.yaml'
    p.write_text(yaml.safe_dump({
        'scenario': str(shipped_scenarios()[0]),
        'grid': {'duration': [duration]},
        'random': {'samples': runs, 'seed': 1,
                   'keys': {'simulator.initial_positions.0': {'uniform': [-0.5, 0.5]}}}}))
    return p


def one(sweep, out: Path, workers: int, ros: bool, batch=None) -> tuple[float, int]:
    from rrp3_sim.sweep import run_sweep
    t0 = time.perf_counter()
    rows = run_sweep(sweep, out, ros=ros, workers=workers, overwrite=True, batch=batch,
                     progress_stream=io.StringIO())
    return time.perf_counter() - t0, sum(r['status'] == 'ok' for r in rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=1000)
    ap.add_argument('--rounds', type=int, default=2)
    ap.add_argument('--duration', type=float, default=1.0, help='s of simulation per run')
    ap.add_argument('--ros', action='store_true', help='each run a full ROS experiment')
    ap.add_argument('--quick', action='store_true', help='a smoke run: 20 runs, 1 round')
    ap.add_argument('--batch', type=int, help="runs per Dask task (default: the sweep's choice)")
    args = ap.parse_args()
    if args.quick:
        args.runs, args.rounds = 20, 1
    banner(f'bench_sweep: {args.runs} runs x {args.duration:g} s, 1 vs 2 workers, '
           f'{"ROS" if args.ros else "fast"} mode')
    print(f'load average: {" ".join(f"{x:.2f}" for x in os.getloadavg())}')
    from rrp3_sim.sweepfile import load_sweep
    best = {1: float('inf'), 2: float('inf')}
    rows = []
    with tempfile.TemporaryDirectory() as d:
        sweep = load_sweep(sweep_file(Path(d), args.runs, args.duration))
        for k in range(args.rounds):
            for w in (1, 2):
                dt, ok = one(sweep, Path(d) / f'out{w}', w, args.ros, args.batch)
                best[w] = min(best[w], dt)
                rows.append([str(k + 1), str(w), fmt(dt), fmt(args.runs / dt), f'{ok}/{args.runs}'])
                print(f'  round {k + 1}, {w} worker(s): {dt:.1f} s ({ok}/{args.runs} ok)', flush=True)
    table(['round', 'workers', 'wall [s]', 'runs/s', 'ok'], rows)
    eff = best[1] / (2.0 * best[2])
    table(['', '1 worker', '2 workers', 'speed-up', 'efficiency'],
          [['best wall [s]', fmt(best[1]), fmt(best[2]), f'{best[1] / best[2]:.2f}x',
            f'{100 * eff:.1f} %']])
    v = Verdicts()
    v.check(f'parallel efficiency, {args.runs} runs, 2 workers', 100 * eff,
            100 * TARGET_EFFICIENCY, '%', higher_is_better=True)
    v.print()
    return 0


if __name__ == '__main__':
    sys.exit(main())
