"""`analyze DIR_or_BAG`: metrics and figures of a recorded run.

DIR is an experiment's output directory (its scenario gives the theory's
predictions) or any rosbag2 bag of the suite's topics. Writes metrics.json and
figures/ beside the bag (into DIR for an experiment).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..bag import BagError, find_bag
from ..scenario import ScenarioError


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog='analyze', description=__doc__.split('\n\n')[0])
    ap.add_argument('path', type=Path, help='experiment directory or rosbag2 bag directory')
    args = ap.parse_args(argv)
    from .report import analyze_run, summary_lines
    try:
        bag = find_bag(args.path)
        run_dir = bag.parent if (bag.parent / 'scenario.yaml').exists() else None
        if run_dir is not None:
            m = analyze_run(run_dir)
            where = run_dir
        else:
            import json
            from .report import analyze_bag
            where = bag.parent / f'{bag.name}_analysis'
            m = analyze_bag(bag, where / 'figures')
            where.mkdir(parents=True, exist_ok=True)
            (where / 'metrics.json').write_text(json.dumps(m, indent=2))
    except (BagError, ScenarioError) as e:
        print(f'analyze: error: {e}', file=sys.stderr)
        return 2
    print('\n'.join(summary_lines(m)))
    print(f'metrics: {where / "metrics.json"}; figures: {where / "figures"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
