"""The report's sections as document blocks, from a run's metrics (metrics.json).

`run_section` is one run's section: `rrp3-demo` puts one per scenario into
report.md and report.html, `analyze --html` one into the run's report.html.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np

from . import document as doc

#: The animation's file name in a run's figures/ (analysis.report writes it).
ANIMATION = 'arm.gif'


def fmt(v, nd: int = 4) -> str:
    """A number or a vector in plain digits: (0.8000, -0.0500, 0.6000)."""
    if isinstance(v, (list, tuple, np.ndarray)):
        return '(' + ', '.join(fmt(x, nd) for x in v) + ')'
    if isinstance(v, float):
        return f'{v:.{nd}f}' if abs(v) >= 1e-3 or v == 0 else f'{v:.3e}'
    return str(v)


def theory_table(m: dict) -> Optional[doc.Table]:
    if not m.get('theory'):
        return None
    return doc.table(('quantity', 'theory', 'measured', 'difference'),
                     [(r['quantity'], fmt(r['predicted']), fmt(r['measured']), r['agreement'])
                      for r in m['theory']])


def metrics_table(m: dict) -> doc.Table:
    rows = []
    if 'error' in m:
        e = m['error']
        rows += [(f'final error ‖e‖ [{e["unit"]}]', fmt(e['final_norm'], 6)),
                 ('final error e', fmt(e['final'], 6)),
                 (f'RMS error [{e["unit"]}]', fmt(e['rms_norm'])),
                 ('settling time (2 %) [s]', fmt(e['settling_time_s'], 3)),
                 ('overshoot per component [%]', fmt(e['overshoot_percent'], 2))]
    if 'force' in m:
        rows += [(f'force {key.replace("_", " ")} [N]', fmt(val, 3))
                 for key, val in m['force'].items()]
    units = m.get('joints', {}).get('effort_units', ('N m', 'N', 'N m'))
    rows += [(f'peak effort per joint [{", ".join(units)}]', fmt(m['peak_effort'], 3)),
             ('energy K + U, initial → final [J]',
              f'{fmt(m["energy_J"]["initial"])} → {fmt(m["energy_J"]["final"])}')]
    return doc.table(('metric', 'value'), rows)


def figure_images(m: dict, figures_dir: str, name: str) -> Optional[doc.Images]:
    """The run's figures (metrics' `figures`, in figures_dir relative to the report)."""
    if not m.get('figures'):
        return None
    return doc.Images(tuple(doc.Image(f'{figures_dir}/{f}', f'{name}: {f}',
                                      animation=f == ANIMATION) for f in m['figures']))


def run_section(heading: doc.Heading, intro: str, m: dict, figures_dir: str,
                name: str) -> list:
    """One run: heading, intro, theory beside measurement, metrics, figures."""
    blocks = [heading, doc.Paragraph(intro)]
    for b in (theory_table(m), metrics_table(m), figure_images(m, figures_dir, name)):
        if b is not None:
            blocks.append(b)
    return blocks


def run_intro(m: dict, where: Path) -> str:
    """A run's intro line from its metrics alone (`analyze --html`)."""
    parts = []
    if m.get('scenario'):
        parts.append(f'Scenario `{m["scenario"]}`')
    if m.get('controller'):
        parts.append(f'controller `{m["controller"]}`')
    parts.append(f'{m["duration_s"]:g} s of simulation')
    if m.get('bag'):
        parts.append(f'bag `{m["bag"]}` ({sum(m["messages"].values())} messages)')
    return ', '.join(parts) + f'; analysed into `{where}`.'


def write(blocks: list, md: Optional[Path], html: Optional[Path], title: str) -> None:
    """The blocks as Markdown (md) and as a self-contained HTML page (html); None skips one."""
    if md is not None:
        Path(md).write_text(doc.markdown(blocks))
    if html is not None:
        Path(html).write_text(doc.html(blocks, title))
