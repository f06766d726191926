"""`rrp3-demo`: the report's whole control chapter, reproduced in one command.

Runs every shipped scenario through the experiment runner (real processes,
lockstep, recorded as rosbag2 bags), analyses each, and writes
runs/<timestamp>/report.md: the model section (DH table, the report's K, U and
tau beside ours from the three dynamics methods) and one section per scheme
with its figures, its metrics, and theory's prediction beside the measurement.
"""
from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from .experiment import ExperimentError, run
from .scenario import ScenarioError, load_scenario, shipped_scenarios


#: Scenarios whose description starts so form the report's second part.
BEYOND = 'Beyond the report'
BEYOND_INTRO = [
    '# Beyond the report', '',
    'The interaction and robust schemes of Siciliano et al. ch. 8–9 that the report does not '
    'run: impedance (9.3), admittance (9.4, the scheme of ros2_control\'s admittance_controller), '
    'hybrid force/motion (9.7) and Slotine–Li adaptive control (8.5.4), and a controller that '
    'runs on a model other than the plant\'s (an unknown payload): inverse dynamics stops at '
    'the steady error theory predicts, adaptive control drives it to zero. Same machinery as '
    'above: separate processes, lockstep, a rosbag2 bag per run, theory beside measurement.', '']


def _fmt(v, nd: int = 4) -> str:
    if isinstance(v, (list, tuple, np.ndarray)):
        return '(' + ', '.join(_fmt(x, nd) for x in v) + ')'
    if isinstance(v, float):
        return f'{v:.{nd}f}' if abs(v) >= 1e-3 or v == 0 else f'{v:.3e}'
    return str(v)


def _offset(value: float, joint: bool) -> str:
    if not joint:
        return f'{value:.4f}'
    if value == 0.0:
        return 'q'
    return f'q {"+" if value > 0 else "−"} {abs(value):.4f}'


def model_section(robot) -> list[str]:
    from rrp3_description.model_report import REFERENCE_STATE, comparison
    p = robot.params
    lines = ['## 1. The model', '',
             f'Robot description: `{p.source}` (the single source of the arm\'s parameters).', '',
             '### DH table (standard convention, A_i = Rz(θ) Tz(d) Tx(a) Rx(α))', '',
             '| row | joint | a [m] | α [rad] | d [m] | θ [rad] |', '|---|---|---|---|---|---|']
    rows = [('base → 0', 'fixed', p.base_dh)]
    rows += [(f'{i} → {i + 1}', f'{j.name} ({j.type})', j.dh) for i, j in enumerate(p.joints)]
    rows += [('3 → ee', 'fixed', p.ee_dh)]
    for name, kind, dh in rows:
        theta = _offset(dh.theta, 'revolute' in kind)
        d = _offset(dh.d, 'prismatic' in kind)
        lines.append(f'| {name} | {kind} | {dh.a:.4f} | {dh.alpha:.4f} | {d} | {theta} |')
    q, qd, qdd = REFERENCE_STATE
    lines += ['', f'### Energies and torques at q = {_fmt(q)}, q̇ = {_fmt(qd)}, q̈ = {_fmt(qdd)}', '',
              '| quantity | method | rrp3 | report | match |', '|---|---|---|---|---|']
    for name, how, values, ref, ok in comparison(robot):
        lines.append(f'| {name} | {how} | {_fmt(values)} | {_fmt(ref)} | {"yes" if ok else "**NO**"} |')
    lines += ['', 'The three inverse-dynamics methods (Lagrange from the derivatives of the '
              'Lagrangian, eqs. 23–26; Lagrange through B, C, g, eqs. 28–30; recursive '
              'Newton–Euler, section 4) agree to 1e-10 at random states (test suite).', '']
    return lines


def scheme_section(k: int, scenario, out: Path, run_dir: Path, result: dict) -> list[str]:
    m = result['metrics']
    rel = run_dir.relative_to(out)
    lines = [f'## {k}. {scenario.description or scenario.name}', '',
             f'Scenario `{scenario.path.name}`, controller `{scenario.law}`, '
             f'{scenario.duration:g} s of simulation; bag `{rel}/bag` '
             f'({sum(result["stats"]["written"].values())} messages, '
             f'{result["stats"]["lost"]} lost).', '']
    if 'theory' in m and m['theory']:
        lines += ['| quantity | theory | measured | difference |', '|---|---|---|---|']
        for row in m['theory']:
            lines.append(f'| {row["quantity"]} | {_fmt(row["predicted"])} | '
                         f'{_fmt(row["measured"])} | {row["agreement"]} |')
        lines.append('')
    lines += ['| metric | value |', '|---|---|']
    if 'error' in m:
        e = m['error']
        lines += [f'| final error ‖e‖ [{e["unit"]}] | {_fmt(e["final_norm"], 6)} |',
                  f'| final error e | {_fmt(e["final"], 6)} |',
                  f'| RMS error [{e["unit"]}] | {_fmt(e["rms_norm"])} |',
                  f'| settling time (2 %) [s] | {_fmt(e["settling_time_s"], 3)} |',
                  f'| overshoot per component [%] | {_fmt(e["overshoot_percent"], 2)} |']
    if 'force' in m:
        for key, val in m['force'].items():
            lines.append(f'| force {key.replace("_", " ")} [N] | {_fmt(val, 3)} |')
    lines += [f'| peak effort per joint [N m, N, N m] | {_fmt(m["peak_effort"], 3)} |',
              f'| energy K + U, initial → final [J] | {_fmt(m["energy_J"]["initial"])} → '
              f'{_fmt(m["energy_J"]["final"])} |', '']
    for fig in m['figures']:
        lines.append(f'![{scenario.name}: {fig}]({rel}/figures/{fig})')
    lines.append('')
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='rrp3-demo', description=__doc__.split('\n\n')[0])
    ap.add_argument('--out', type=Path, help='output directory (default runs/<timestamp>)')
    ap.add_argument('--only', nargs='*', help='run only these scenarios (names)')
    args = ap.parse_args(argv)
    from rrp3_description import load_robot
    out = args.out or Path('runs') / datetime.now().strftime('%Y%m%d_%H%M%S')
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    robot = load_robot()
    report = ['# rrp3: the report\'s control chapter, reproduced', '',
              f'Generated {datetime.now().isoformat(timespec="seconds")} by `make demo`. '
              'Every scheme ran as separate ROS 2 processes (simulator, controller, recorder) '
              'over Fast DDS in lockstep, recorded as a rosbag2 (MCAP) bag and analysed from it.', '']
    report += model_section(robot)
    paths = shipped_scenarios()
    if args.only:
        paths = [p for p in paths if load_scenario(p).name in args.only]
    failures = []
    beyond = False
    for k, path in enumerate(paths, start=2):
        try:
            scenario = load_scenario(path)
            if not beyond and scenario.description.startswith(BEYOND):
                beyond = True
                report += BEYOND_INTRO
            print(f'[demo] ({k - 1}/{len(paths)}) {scenario.name}', flush=True)
            run_dir = out / scenario.name
            result = run(scenario, run_dir, overwrite=True)
            report += scheme_section(k, scenario, out, run_dir, result)
        except (ScenarioError, ExperimentError) as e:
            failures.append(f'{path.name}: {e}')
            report += [f'## {k}. {path.stem}: FAILED', '', f'```\n{e}\n```', '']
    report += ['---', f'{len(paths)} scenarios in {time.monotonic() - t0:.0f} s wall.', '']
    (out / 'report.md').write_text('\n'.join(report))
    print(f'[demo] report: {(out / "report.md").resolve()}')
    if failures:
        print('[demo] failed: ' + '; '.join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
