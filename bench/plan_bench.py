"""Path planning against the joint-angle baseline, measured in the same run.

* ``plan``: :func:`fold_planner.planning.planner.plan` (method ``auto``, default limits and
  resolution) between random deformations of a random developable fold, n = 6 and
  n = 100, within one stratum and across strata, as a linkage (``physical=False``: half
  the random samples penetrate, which a physical plan refuses);
* the trajectory of about 1000 points: :func:`fold_planner.planning.timing.parametrise` alone;
* the baseline on the same pairs: the crease angles interpolated at the same
  resolution and re-closed by ``least_squares`` at every point, from the interpolated
  point (projection) or from the previous closed point (continuation).  It has no
  time parametrisation, so it does less work than ``plan``.
"""

from typing import Dict, List

import numpy as np

from baselines import interpolate_and_close
from common import developable_fold, seconds
from fold_planner import SingleVertexFold
from fold_planner.planning import planner, timing

#: (n, planned pairs, baseline pairs) per fold size.
SIZES = ((6, 20, 5), (100, 5, 1))
#: Points of the trajectory case.
TRAJECTORY_POINTS = 1000


def _plans(fold: SingleVertexFold, pairs: List, baseline_pairs: int) -> Dict[str, object]:
    plan_s, points, ends = [], [], []
    for start, goal in pairs:
        plan_s.append(seconds(lambda: planner.plan(fold, start, goal, physical=False),
                              repeat=3))
        positions = planner.plan(fold, start, goal, physical=False).trajectory.positions
        points.append(len(positions))
        ends.append(positions[[0, -1]])
    row: Dict[str, object] = {'plan_median_s': float(np.median(plan_s)),
                              'plan_max_s': float(np.max(plan_s)),
                              'points_median': int(np.median(points))}
    for warm, name in ((False, 'projection'), (True, 'continuation')):
        runs = []
        for first, last in ends[:baseline_pairs]:
            runs.append(interpolate_and_close(fold, first, last, timing.RESOLUTION, warm))
        row[name] = {
            'median_s': float(np.median([r['seconds'] for r in runs])),
            'paths': len(runs),
            'paths_with_open_points': sum(r['failed'] > 0 for r in runs),
            'paths_with_jumps': sum(r['jumps'] > 0 for r in runs),
            'paths_missing_the_goal': sum(not r['reached'] for r in runs),
            'jumps_per_point': float(sum(r['jumps'] for r in runs)
                                     / sum(r['points'] for r in runs))}
    return row


def _trajectory(rng: np.random.Generator) -> Dict[str, object]:
    """Parametrise a 6-crease path to flat with about TRAJECTORY_POINTS points."""
    fold = developable_fold(6, rng)
    start = fold.sample(1, rng=rng)[0]
    result = planner.plan(fold, start, 'flat', method='linear', physical=False)
    signs = np.array([s.signs for s in result.segments])
    limits = np.full(fold.n, planner.DEFAULT_MAX_VELOCITY), \
        np.full(fold.n, planner.DEFAULT_MAX_ACCELERATION)
    names = result.trajectory.joint_names
    resolution = timing.RESOLUTION * len(result.trajectory.time_from_start) / TRAJECTORY_POINTS

    def run():
        return timing.parametrise(fold, result.waypoints, signs, *limits, names, resolution,
                                  ends=(result.start, result.goal))

    points = len(run().time_from_start)
    flat = fold.flat().fold_angles
    step = np.abs(np.angle(np.exp(1j * (flat - start.fold_angles)))).max() / (points - 1)
    baseline = interpolate_and_close(fold, start.fold_angles, flat, step, warm=True)
    return {'points': points, 'seconds': seconds(run, repeat=20),
            'baseline_points': baseline['points'], 'baseline_s': baseline['seconds']}


def run(rng: np.random.Generator) -> Dict[str, object]:
    """All planning figures (seconds); prints progress."""
    results: Dict[str, object] = {}
    for n, count, baseline_pairs in SIZES:
        fold = developable_fold(n, rng)
        batch = fold.sample(2 * count, rng=rng)
        planner.plan(fold, batch[0], batch[1], physical=False)    # build caches
        across = [(batch[2 * k], batch[2 * k + 1]) for k in range(count)]
        within = [(a, (b.diagonals, a.signs)) for a, b in across]
        for name, pairs in (('within', within), ('across', across)):
            results[f'plan_n{n}_{name}'] = _plans(fold, pairs, baseline_pairs)
            print(f'plan n = {n}, {name} strata done', flush=True)
    results['trajectory'] = _trajectory(rng)
    return results


def table(results: Dict[str, object]) -> str:
    """Markdown tables of ``run``'s figures."""
    ms = 1e3
    lines = ['| plan (auto) | fold_planner median (max) | points | baseline projection | '
             'ratio | its paths with jumps / open points / wrong end | baseline continuation '
             '| its paths with jumps / wrong end |', '|---|---|---|---|---|---|---|---|']
    for key, r in results.items():
        if not key.startswith('plan_'):
            continue
        n, name = key[len('plan_n'):].split('_')
        p, c = r['projection'], r['continuation']
        lines.append(
            f"| n = {n}, {name} strata | {r['plan_median_s'] * ms:.1f} ms "
            f"({r['plan_max_s'] * ms:.0f} ms) | {r['points_median']} | "
            f"{p['median_s'] * ms:.0f} ms | {p['median_s'] / r['plan_median_s']:.0f}x | "
            f"{p['paths_with_jumps']} / {p['paths_with_open_points']} / "
            f"{p['paths_missing_the_goal']} of {p['paths']} | {c['median_s'] * ms:.0f} ms | "
            f"{c['paths_with_jumps']} / {c['paths_missing_the_goal']} of {c['paths']} |")
    t = results['trajectory']
    lines.append(f"\nTrajectory of {t['points']} points (n = 6): {t['seconds'] * ms:.1f} ms; "
                 f"the baseline re-closing {t['baseline_points']} points: "
                 f"{t['baseline_s'] * ms:.0f} ms ({t['baseline_s'] / t['seconds']:.0f}x)")
    return '\n'.join(lines)
