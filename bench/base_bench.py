"""Flat to classic bases: physical plans against the joint-angle baseline, same run.

``plan`` folds a one-vertex base from flat to its fully folded target with its
mountain / valley assignment kept, no crease passing +-pi and no penetration.  The
baseline interpolates the crease angles straight from flat to the target at the same
resolution and re-closes every point with ``least_squares`` (continuation from the
previous point); we count its points off the assignment and whether it ends on target.
"""

from typing import Dict, List

import numpy as np

from baselines import interpolate_and_close
from common import seconds
from fold_planner import SingleVertexFold
from fold_planner.planning import planner, timing
from fold_planner.planning.targets import FoldAngleGoal

PI = np.pi
#: name, sector angles (deg), assignment, target fold angles (rad).
BASES = (
    ('waterbomb base', (45, 90, 45, 45, 90, 45), 'VMMVMM', (PI, -PI, -PI, PI, -PI, -PI)),
    ('preliminary (square) base', (45,) * 8, 'VUVMVUVM', (PI, 0, PI, -PI, PI, 0, PI, -PI)),
    ('90-90-90-90 folded in half', (90,) * 4, 'UVUV', (0, PI, 0, PI)),
    ('degree 4 (80, 120, 100, 60)', (80, 120, 100, 60), 'VVVM', (PI, PI, PI, -PI)),
)


def _base(sectors, assignment: str, target) -> Dict[str, object]:
    fold = SingleVertexFold(np.radians(sectors), assignment=assignment)
    goal = FoldAngleGoal(dict(enumerate(target)))
    result = planner.plan(fold, 'flat', goal)
    closed = interpolate_and_close(fold, np.zeros(fold.n), np.array(target, dtype=float),
                                   timing.RESOLUTION, warm=True)
    return {'plan_s': seconds(lambda: planner.plan(fold, 'flat', goal), repeat=5),
            'points': len(result.trajectory.time_from_start),
            'duration_s': result.trajectory.duration,
            'bound_s': result.trajectory.time_optimal_bound,
            'charts': len({s.chart.tree.spec for s in result.segments}),
            'baseline_s': closed['seconds'], 'baseline_jumps': closed['jumps'],
            'baseline_reached': closed['reached'], 'baseline_open': closed['failed']}


def run() -> Dict[str, Dict[str, object]]:
    """Figures of every base (seconds); prints progress."""
    results = {}
    for name, sectors, assignment, target in BASES:
        try:
            results[name] = _base(sectors, assignment, target)
        except ValueError as err:          # an outcome: report it, do not hide the row
            results[name] = {'error': str(err)}
        print(f'{name} done', flush=True)
    return results


def table(results: Dict[str, Dict[str, object]]) -> str:
    """A markdown table of ``run``'s figures."""
    lines: List[str] = [
        '| flat to | plan (median of 5) | points | duration / bound | charts | baseline '
        '(interpolate + least_squares) | ratio | baseline jumps / open points / on target |',
        '|---|---|---|---|---|---|---|---|']
    for name, r in results.items():
        if 'error' in r:
            lines.append(f"| {name} | {r['error'][:80]} | | | | | | |")
            continue
        lines.append(
            f"| {name} | {r['plan_s'] * 1e3:.1f} ms | {r['points']} | "
            f"{r['duration_s']:.2f} / {r['bound_s']:.2f} s | {r['charts']} | "
            f"{r['baseline_s'] * 1e3:.0f} ms | {r['baseline_s'] / r['plan_s']:.0f}x | "
            f"{r['baseline_jumps']} / {r['baseline_open']} / {r['baseline_reached']} |")
    return '\n'.join(lines)
