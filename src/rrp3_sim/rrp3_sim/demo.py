"""`rrp3-demo`: the report's whole control chapter, reproduced in one command.

Runs every shipped scenario through the experiment runner (real processes,
lockstep, recorded as rosbag2 bags), analyses each, and writes
runs/<timestamp>/report.md and report.html (one report model, analysis/document.py,
rendered twice): the model section (DH table, the report's K, U and tau beside
ours from the three dynamics methods) and one section per scheme with the arm
in motion (figures/arm.gif, drawn from the run's bag), its figures, its metrics,
and theory's prediction beside the measurement; then "Other arms": the
scenarios of the other shipped arms (config/scenarios/other_arms/, the planar
2R and the Panda) in fast mode, theory beside measurement (analysis/other_arms.py).
"""
from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime
from pathlib import Path

from .analysis import document as doc
from .analysis import other_arms
from .analysis.sections import fmt, run_section, write
from .experiment import ExperimentError, run
from .scenario import ScenarioError, load_scenario, other_arm_scenarios, shipped_scenarios


#: Scenarios whose description starts so form the report's second part.
BEYOND = 'Beyond the report'
BEYOND_INTRO = [
    doc.Heading(1, 'Beyond the report'),
    doc.Paragraph(
        'The interaction and robust schemes of Siciliano et al. ch. 8–9 that the report does not '
        'run: impedance (9.3), admittance (9.4, the scheme of ros2_control\'s admittance_controller), '
        'hybrid force/motion (9.7) and Slotine–Li adaptive control (8.5.4), and a controller that '
        'runs on a model other than the plant\'s (an unknown payload): inverse dynamics stops at '
        'the steady error theory predicts, adaptive control drives it to zero. Same machinery as '
        'above: separate processes, lockstep, a rosbag2 bag per run, theory beside measurement.')]
TITLE = 'rrp3: the report\'s control chapter, reproduced'


def _offset(value: float, joint: bool) -> str:
    if not joint:
        return f'{value:.4f}'
    if value == 0.0:
        return 'q'
    return f'q {"+" if value > 0 else "−"} {abs(value):.4f}'


def model_section(robot) -> list:
    """The model's section: its DH table, the report's K, U and tau beside ours."""
    from rrp3_description.model_report import REFERENCE_STATE, comparison
    p = robot.params
    rows = [('base → 0', 'fixed', p.base_dh)]
    rows += [(f'{i} → {i + 1}', f'{j.name} ({j.type})', j.dh) for i, j in enumerate(p.joints)]
    rows += [(f'{len(p.joints)} → ee', 'fixed', p.ee_dh)]
    dh = doc.table(('row', 'joint', 'a [m]', 'α [rad]', 'd [m]', 'θ [rad]'),
                   [(name, kind, f'{d.a:.4f}', f'{d.alpha:.4f}', _offset(d.d, 'prismatic' in kind),
                     _offset(d.theta, 'revolute' in kind)) for name, kind, d in rows])
    q, qd, qdd = REFERENCE_STATE
    energies = doc.table(('quantity', 'method', 'rrp3', 'report', 'match'),
                         [(name, how, fmt(values), fmt(ref), 'yes' if ok else '**NO**')
                          for name, how, values, ref, ok in comparison(robot)])
    return [doc.Heading(2, '1. The model'),
            doc.Paragraph(f'Robot description: `{p.source}` (the single source of the arm\'s '
                          'parameters).'),
            doc.Heading(3, 'DH table (standard convention, A_i = Rz(θ) Tz(d) Tx(a) Rx(α))'), dh,
            doc.Heading(3, f'Energies and torques at q = {fmt(q)}, q̇ = {fmt(qd)}, q̈ = {fmt(qdd)}'),
            energies,
            doc.Paragraph('The three inverse-dynamics methods (Lagrange from the derivatives of the '
                          'Lagrangian, eqs. 23–26; Lagrange through B, C, g, eqs. 28–30; recursive '
                          'Newton–Euler, section 4) agree to 1e-10 at random states (test suite).')]


def scheme_section(k: int, scenario, out: Path, run_dir: Path, result: dict) -> list:
    """One scheme's section: its run's theory rows, metrics, figures and animation."""
    rel = run_dir.relative_to(out).as_posix()
    intro = (f'Scenario `{scenario.path.name}`, controller `{scenario.law}`, '
             f'{scenario.duration:g} s of simulation; bag `{rel}/bag` '
             f'({sum(result["stats"]["written"].values())} messages, '
             f'{result["stats"]["lost"]} lost).')
    return run_section(doc.Heading(2, f'{k}. {scenario.description or scenario.name}'), intro,
                       result['metrics'], f'{rel}/figures', scenario.name)


def other_arm_runs(paths, out: Path, failures: list) -> list:
    """Each other-arm scenario in fast mode into out/other_arms/<name>; their ArmRuns
    (a scenario that fails to load or run: a failed one, its reason also in failures)."""
    from .fast import FastRunError, run as fast_run
    runs = []
    for i, path in enumerate(paths, start=1):
        run_dir = out / 'other_arms' / path.stem
        try:
            scenario = load_scenario(path)
            print(f'[demo] other arms ({i}/{len(paths)}) {scenario.name}', flush=True)
            fast_run(scenario, run_dir, overwrite=True)
            runs.append(other_arms.read_run(run_dir, scenario.name))
        except (ScenarioError, FastRunError, ValueError) as e:
            failures.append(f'{path.name}: {e}')
            robot_file, tip = other_arms.scenario_robot(path)
            runs.append(other_arms.failed_run(path.stem, run_dir, robot_file, str(e), tip))
    return runs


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
    report = [doc.Heading(1, TITLE), doc.Paragraph(
        f'Generated {datetime.now().isoformat(timespec="seconds")} by `make demo`. '
        'Every scheme ran as separate ROS 2 processes (simulator, controller, recorder) '
        'over Fast DDS in lockstep, recorded as a rosbag2 (MCAP) bag and analysed from it.')]
    report += model_section(robot)
    paths, others = shipped_scenarios(), other_arm_scenarios()
    if args.only:
        paths = [p for p in paths if load_scenario(p).name in args.only]
        others = [p for p in others if p.stem in args.only]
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
            report += [doc.Heading(2, f'{k}. {path.stem}: FAILED'), doc.Code(str(e))]
    if others:
        report += other_arms.section(other_arm_runs(others, out, failures), out,
                                     len(paths) + 2)
    report += [doc.Rule(), doc.Paragraph(f'{len(paths) + len(others)} scenarios in '
                                         f'{time.monotonic() - t0:.0f} s wall.')]
    write(report, out / 'report.md', out / 'report.html', TITLE)
    print(f'[demo] report: {(out / "report.md").resolve()} and report.html beside it')
    if failures:
        print('[demo] failed: ' + '; '.join(failures), file=sys.stderr)
        return 1
    return 0


if __name__ == '__main__':
    sys.exit(main())
