"""`analyze DIR_or_BAG`: metrics, figures, the arm's animation and a page of a recorded run.

DIR is an experiment's output directory (its scenario gives the theory's
predictions and the wall) or any rosbag2 bag of the suite's topics. Writes
metrics.json and figures/ (the PNG plots and arm.gif, the arm in motion) beside
the bag (into DIR for an experiment, else into BAG_analysis/), and with --html
report.html there: the run's section of the demo's report (theory beside
measurement, metrics, figures, animation), self-contained, images by relative
paths.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rrp3_ros.validation import ParameterValueError

from ..bag import BagError, find_bag
from ..scenario import ScenarioError


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='analyze', description=__doc__.split('\n\n')[0],
                                 epilog=__doc__.split('\n\n', 1)[1])
    ap.add_argument('path', type=Path, help='experiment directory or rosbag2 bag directory')
    ap.add_argument('--animation', action=argparse.BooleanOptionalAction, default=True,
                    help='figures/arm.gif, the arm in motion from the bag (default: on; '
                         '~1 s, 0.1-0.3 MB)')
    ap.add_argument('--html', action='store_true',
                    help='also report.html beside metrics.json: the run\'s metrics, theory, '
                         'figures and animation on one page')
    ap.add_argument('--no-figures', action='store_true',
                    help='metrics.json only: no images at all (no PNGs, no animation)')
    ap.add_argument('--robot', metavar='FILE',
                    help='a bag without a scenario: the robot it ran (robot YAML, .urdf or '
                         'package:// URI; default: the packaged arm)')
    ap.add_argument('--tip-link', default='', help='with --robot FILE.urdf: the chain\'s tip link')
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    from .report import analyze_bag, analyze_run, summary_lines
    try:
        bag = find_bag(args.path)
        run_dir = bag.parent if (bag.parent / 'scenario.yaml').exists() else None
        if run_dir is not None:
            m = analyze_run(run_dir, figures=not args.no_figures, animation=args.animation)
            where = run_dir
        else:
            import json
            where = bag.parent / f'{bag.name}_analysis'
            robot = None
            if args.robot:
                from rrp3_ros.validation import robot_model
                robot = robot_model(args.robot, 0.0, '', args.tip_link)
            m = analyze_bag(bag, None if args.no_figures else where / 'figures',
                            animation=args.animation, robot=robot)
            where.mkdir(parents=True, exist_ok=True)
            (where / 'metrics.json').write_text(json.dumps(m, indent=2))
    except (BagError, ScenarioError, ParameterValueError) as e:
        print(f'analyze: error: {e}', file=sys.stderr)
        return 2
    print('\n'.join(summary_lines(m)))
    said = f'metrics: {where / "metrics.json"}'
    if m['figures']:
        said += f'; figures: {where / "figures"}'
    if args.html:
        from . import document as doc
        from .sections import run_intro, run_section, write
        name = m.get('scenario') or m.get('controller') or bag.name
        title = f'rrp3: {name}'
        write([doc.Heading(1, title), *run_section(
                  doc.Heading(2, m.get('description') or name), run_intro(m, where), m,
                  'figures', name)],
              None, where / 'report.html', title)
        said += f'; page: {where / "report.html"}'
    print(said)
    return 0


if __name__ == '__main__':
    sys.exit(main())
