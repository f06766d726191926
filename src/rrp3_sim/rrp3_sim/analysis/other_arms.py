"""The report's "Other arms": the shipped scenarios of arms other than the
report's (config/scenarios/other_arms/), from their run directories.

A run directory is what `experiment` (ROS or --fast) writes: metrics.json
(status, metrics, theory rows, the arm's joints), scenario.yaml (its `robot:`
the arm's file), figures/. The section has a summary table (every theory row
beside the measurement, per run: the arm, the law, final error, settling time,
peak effort as a share of the limit), then one subsection per arm with each
run's section (theory, metrics, figures, animation) as in the report's part.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import yaml

from . import document as doc
from .sections import fmt, run_section

TITLE = 'Other arms'
INTRO = (
    'The same control laws on the other shipped arms: the planar two-link arm of Siciliano et '
    'al. (sec. 7.3.2, with motors; `config/planar2r.yaml`, in the x-z plane under gravity) and '
    'the Franka Emika Panda (7 joints, `urdf/panda.urdf`, written from Franka\'s documentation '
    'and Gaz et al. 2019). Each scenario (`config/scenarios/other_arms/`) gives the robot once '
    'for the simulator and the controller, and ran in fast mode (one process, the nodes\' '
    'stepping code, the same bag as the ROS lockstep run). Theory beside measurement: joint PD '
    '+ gravity and operational PD + gravity end at the target (zero steady error); inverse '
    'dynamics after a set-point step follows its error dynamics e\'\' + K_D e\' + K_P e = 0 '
    '(settling time and overshoot from K_P, K_D); passive compliance rests at '
    '(K_P + K n nᵀ) x_e = K_P x_d + K n nᵀ x_r.')


@dataclass(frozen=True)
class ArmRun:
    """One run of an other-arm scenario: its directory and what it wrote there."""

    name: str
    run_dir: Path
    metrics: dict
    robot_file: str          #: the scenario's robot.description_file ('' if none)
    tip_link: str = ''

    @property
    def ok(self) -> bool:
        return self.metrics.get('status', 'ok') == 'ok' and 'duration_s' in self.metrics


def scenario_robot(path: Path) -> tuple:
    """(description_file, tip_link) of a scenario file's `robot:` ('' where not given or
    the file cannot be read)."""
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError):
        return '', ''
    robot = (doc.get('robot') if isinstance(doc, dict) else None) or {}
    if not isinstance(robot, dict):
        return '', ''
    return str(robot.get('description_file', '') or ''), str(robot.get('tip_link', '') or '')


def read_run(run_dir: Path, name: Optional[str] = None) -> ArmRun:
    """An ArmRun from a run directory (metrics.json, scenario.yaml)."""
    run_dir = Path(run_dir)
    m = json.loads((run_dir / 'metrics.json').read_text())
    return ArmRun(name or m.get('scenario') or run_dir.name, run_dir, m,
                  *scenario_robot(run_dir / 'scenario.yaml'))


def failed_run(name: str, run_dir: Path, robot_file: str, reason: str,
               tip_link: str = '') -> ArmRun:
    """A run that did not produce metrics (a refused scenario, a failed start)."""
    return ArmRun(name, Path(run_dir), {'scenario': name, 'status': 'failed', 'reason': reason},
                  robot_file, tip_link)


def _arm_name(r: ArmRun) -> str:
    f = r.robot_file or 'the packaged arm'
    return f.rsplit('/', 1)[-1] + (f' (tip {r.tip_link})' if r.tip_link else '')


def _peak_share(m: dict) -> str:
    """The largest peak effort as a share of its joint's limit."""
    limits = m.get('joints', {}).get('effort_limits')
    if not limits or 'peak_effort' not in m:
        return '—'
    return fmt(max(p / lim for p, lim in zip(m['peak_effort'], limits)), 3)


def summary_table(runs: list) -> doc.Table:
    """One row per theory row of each run (a run without one: one row), the run's
    metrics beside it."""
    rows = []
    for r in runs:
        m = r.metrics
        if not r.ok:
            rows.append((f'`{r.name}`', _arm_name(r), '—', f'**{m.get("status", "failed")}**: '
                         f'{m.get("reason", "")}', '—', '—', '—', '—', '—', '—'))
            continue
        e = m.get('error', {})
        common = (f'`{r.name}`', _arm_name(r), f'`{m.get("controller", "")}`')
        tail = (fmt(e.get('final_norm'), 6) if e else '—',
                fmt(e.get('settling_time_s'), 3) if e else '—',
                _peak_share(m))
        theory = m.get('theory') or []
        if not theory:
            rows.append(common + ('(theory gives no number here)', '—', '—', '—') + tail)
        for t in theory:
            rows.append(common + (t['quantity'], fmt(t['predicted']), fmt(t['measured']),
                                  t['agreement']) + tail)
    return doc.table(('scenario', 'arm', 'law', 'theory', 'predicted', 'measured', 'difference',
                      'final ‖e‖', 'settling [s]', 'peak effort / limit'), rows)


def _joints_line(m: dict) -> str:
    j = m.get('joints')
    if not j:
        return ''
    return (f'{len(j["names"])} joints: ' + ', '.join(
        f'`{n}` [{u}]' for n, u in zip(j['names'], j['position_units'])) + '. ')


def _law_rank(r: ArmRun) -> tuple:
    """The report's order of the laws (rrp3_controllers' LAWS), then failed runs by name."""
    from rrp3_controllers.laws import LAWS
    order = list(LAWS)
    law = r.metrics.get('controller')
    return (order.index(law) if law in order else len(order), r.name)


def section(runs: list, out: Path, number: int) -> list:
    """The "Other arms" blocks: heading (numbered `number`), intro, the summary table, then
    per arm (in the order of first appearance) its runs' sections, the laws in the report's
    order; figure paths relative to out (the report's directory)."""
    out = Path(out)
    arms: dict = {}
    for r in runs:
        arms.setdefault(_arm_name(r), []).append(r)
    arms = {arm: sorted(rs, key=_law_rank) for arm, rs in arms.items()}
    runs = [r for rs in arms.values() for r in rs]
    blocks = [doc.Heading(1, TITLE), doc.Paragraph(INTRO), summary_table(runs)]
    for k, (arm, arm_runs) in enumerate(arms.items()):
        first_ok = next((r for r in arm_runs if r.ok), None)
        blocks += [doc.Heading(2, f'{number}.{k + 1} {arm}'),
                   doc.Paragraph(f'Robot `{arm_runs[0].robot_file}`. '
                                 + (_joints_line(first_ok.metrics) if first_ok else ''))]
        for r in arm_runs:
            if not r.ok:
                blocks += [doc.Heading(3, f'{r.name}: {r.metrics.get("status", "failed").upper()}'),
                           doc.Code(str(r.metrics.get('reason', '')))]
                continue
            rel = r.run_dir.relative_to(out).as_posix()
            m = r.metrics
            intro = (f'Scenario `{r.name}`, controller `{m.get("controller", "")}`, '
                     f'{m["duration_s"]:g} s of simulation'
                     + (f', {m["run"]["mode"]} mode' if m.get('run') else '')
                     + (f'; bag `{rel}/bag`' if m.get('bag') else '') + '.')
            blocks += run_section(doc.Heading(3, m.get('description') or r.name), intro, m,
                                  f'{rel}/figures', r.name)
    return blocks
