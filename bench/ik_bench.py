"""Fold-angle inverse kinematics against the solver it replaced, measured in the same run.

* goals: on a random developable fold (``fan:0``) per size, random reachable fold-angle
  goals: 1 to 3 creases whose targets are the fold angles of a sampled deformation (random
  stratum), solved from another sample;
* :func:`fold_planner.planning.targets.solve_fold_angles` on every goal, and the baseline
  (``ik_baseline.py``: the SQP with finite-difference Jacobians of full forward kinematics
  and OSQP steps, as it was before issue 8) on the first ones;
* per size: median and worst wall time, goals met to ``IK_TOLERANCE`` (1e-9 rad, checked by
  forward kinematics; the baseline aimed at 1e-6) and the largest fold-angle error.

Run alone with ``python bench/ik_bench.py``, or from ``run_all.py``: ``run(rng)`` then
``table(results)``.
"""

import time
from typing import Callable, Dict, List

import numpy as np

import ik_baseline
from common import developable_fold
from fold_planner import SingleVertexFold
from fold_planner.errors import FoldInputError, PlanningError
from fold_planner.planning.targets import FoldAngleGoal, IK_TOLERANCE, solve_fold_angles

#: (n, goals, baseline goals) per fold size.
SIZES = ((6, 40, 40), (12, 40, 40), (40, 40, 20), (100, 10, 4))


def _goals(fold: SingleVertexFold, count: int, rng: np.random.Generator) -> List:
    """``count`` (goal, start diagonals, start signs) with targets from sampled deformations."""
    targets = fold.sample(count, rng=rng)
    starts = fold.sample(count, rng=rng)
    goals = []
    for k in range(count):
        creases = rng.choice(fold.n, size=int(rng.integers(1, 4)), replace=False)
        angles = {int(c): float(targets.fold_angles[k, c]) for c in creases}
        goals.append((FoldAngleGoal(angles), starts.diagonals[k], starts.signs[k]))
    return goals


def _solve_all(solver: Callable, fold: SingleVertexFold, goals: List) -> Dict[str, object]:
    """Time ``solver`` on every goal; check each result by forward kinematics."""
    times, errors, met = [], [], 0
    for goal, beta, signs in goals:
        start = time.perf_counter()
        try:
            result = solver(fold, goal, beta, signs, rng=0)
        except PlanningError:
            result = None
        times.append(time.perf_counter() - start)
        try:
            rho = fold.forward(result[0], result[1]).fold_angles
        except (TypeError, FoldInputError):          # no result, or not one forward accepts
            continue
        creases = list(goal.fold_angles)
        wanted = np.array(list(goal.fold_angles.values()))
        error = float(np.max(np.abs(np.angle(np.exp(1j * (rho[creases] - wanted))))))
        errors.append(error)
        met += error <= IK_TOLERANCE
    return {'median_s': float(np.median(times)), 'max_s': float(np.max(times)),
            'goals': len(goals), 'met': met, 'max_error_rad': max(errors, default=np.nan)}


def run(rng: np.random.Generator) -> Dict[str, object]:
    """IK figures per fold size (seconds, rad); prints progress."""
    results: Dict[str, object] = {}
    for n, count, baseline_count in SIZES:
        fold = developable_fold(n, rng)
        goals = _goals(fold, count, rng)
        solve_fold_angles(fold, *goals[0])                     # build caches
        ik_baseline.solve_fold_angles(fold, *goals[0])
        results[f'ik_n{n}'] = {'new': _solve_all(solve_fold_angles, fold, goals),
                               'baseline': _solve_all(ik_baseline.solve_fold_angles, fold,
                                                      goals[:baseline_count])}
        print(f'ik n = {n} done', flush=True)
    return results


def table(results: Dict[str, object]) -> str:
    """A markdown table of ``run``'s figures."""
    ms = 1e3
    lines = ['| IK, reachable goals | fold_planner median (worst) | met, largest error | '
             'baseline median (worst) | met, largest error | ratio of medians |',
             '|---|---|---|---|---|---|']
    for key, r in results.items():
        new, old = r['new'], r['baseline']
        lines.append(
            f"| n = {key[len('ik_n'):]} | {new['median_s'] * ms:.1f} ms "
            f"({new['max_s'] * ms:.0f} ms) | {new['met']} of {new['goals']}, "
            f"{new['max_error_rad']:.0e} rad | {old['median_s'] * ms:.0f} ms "
            f"({old['max_s'] * ms:.0f} ms) | {old['met']} of {old['goals']}, "
            f"{old['max_error_rad']:.0e} rad | "
            f"{old['median_s'] / new['median_s']:.0f}x |")
    return '\n'.join(lines)


if __name__ == '__main__':
    print(table(run(np.random.default_rng(2026))))
