#!/usr/bin/env python3
"""Run the four benchmarks in sequence (what `make bench` calls).

    .venv/bin/python bench/run_all.py [--quick] [--no-profile]

Each script runs in its own interpreter (a crash in one does not stop the
others) with its output streamed as it comes; at the end, every PASS/MISS line
again, and the wall time of each script. Exit status: 0 when all four ran
(targets missed or not: they are measurements, not tests), 1 when one failed.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ('bench_model.py', 'bench_loop.py', 'bench_recording.py', 'bench_fast.py')


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--quick', action='store_true', help='smoke run: fewer repeats, shorter runs')
    ap.add_argument('--no-profile', action='store_true', help='skip the miss analyses')
    args = ap.parse_args()
    extra = (['--quick'] if args.quick else [])
    verdicts: list[str] = []
    times: list[tuple[str, float, int]] = []
    t_all = time.perf_counter()
    for name in SCRIPTS:
        argv = [sys.executable, str(HERE / name)] + extra
        if args.no_profile and name not in ('bench_recording.py', 'bench_fast.py'):
            argv.append('--no-profile')
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                bufsize=1)
        assert proc.stdout is not None
        for line in proc.stdout:
            sys.stdout.write(line)
            s = line.strip()
            if s.startswith('PASS ') or s.startswith('MISS '):
                verdicts.append(f'{name}: {s}')
        code = proc.wait()
        times.append((name, time.perf_counter() - t0, code))
        print(flush=True)
    print('=' * 78)
    print('summary of all targets')
    print('=' * 78)
    for v in verdicts:
        print(v)
    n_pass = sum(1 for v in verdicts if ': PASS ' in v)
    print(f'\n{n_pass} PASS, {len(verdicts) - n_pass} MISS')
    for name, t, code in times:
        print(f'{name:20s} {t:6.1f} s  {"ok" if code == 0 else f"FAILED (exit {code})"}')
    print(f'{"total":20s} {time.perf_counter() - t_all:6.1f} s')
    return 0 if all(c == 0 for _, _, c in times) else 1


if __name__ == '__main__':
    sys.exit(main())
