"""Scale: sampling throughput and fold-angle goals at n = 100, 1000 and 2000 creases.

* sampling: the largest batch one request may ask for (``budget.MAX_SAMPLE_WORK``
  crease-deformations) through ``fold.sample(...).fold_angles`` (chunked, budget checks),
  against the core kernels called once on the whole batch in the same process (the tree
  draw, forward kinematics, fold angles): the ratio is the overhead of the API, 1.0 at best;
  and against ``fold.sample(1)`` in a loop (per-sample Python work), per sample;
* fold-angle goals ``{i: angle}`` on random convex-ish folds (``uniform(0.5, 1.5)`` sector
  angles scaled to ``2 pi`` and to ``2 pi - 0.3``): targets from sampled deformations
  (reachable) and from ``uniform(-pi, pi)`` (reachable or not), from a sample and from the
  flat state; median and worst wall time, and the ratio of medians to n = 100;
* every core operation at ``budget.MAX_CREASES``: wall time and the peak memory traced
  (tracemalloc; HiGHS's own memory is not traced).

Run alone with ``python bench/scale_bench.py``, or from ``run_all.py``: ``run(rng)`` then
``table(results)``.
"""

import time
import tracemalloc
from typing import Callable, Dict, List, Tuple

import numpy as np

from fold_planner import budget, SingleVertexFold
from fold_planner.errors import PlanningError
from fold_planner.planning.planner import plan
from fold_planner.planning.targets import FoldAngleGoal, solve_fold_angles
from fold_planner.simplex import kinematics

SIZES = (100, 1000, 2000)
#: Goals per fold and start (reachable, random).
GOALS = 4
#: ``fold.sample(1)`` calls timed for the per-sample baseline.
LOOP_SAMPLES = 50


def convex_fold(n: int, rng: np.random.Generator, developable: bool) -> SingleVertexFold:
    """Sector angles ``uniform(0.5, 1.5)`` scaled to sum to ``2 pi`` (or ``2 pi - 0.3``)."""
    alpha = rng.uniform(0.5, 1.5, n)
    return SingleVertexFold(alpha * (2 * np.pi - (0.0 if developable else 0.3)) / alpha.sum())


def timed(action: Callable[[], object]) -> Tuple[float, object]:
    """Wall time of one call, s, and its result."""
    start = time.perf_counter()
    out = action()
    return time.perf_counter() - start, out


def sampling_row(fold: SingleVertexFold, rng: np.random.Generator) -> Dict[str, float]:
    """Seconds per sample: API batch, core kernels on the same batch, and a loop of 1."""
    count = budget.MAX_SAMPLE_WORK // fold.n
    fold.sample(2, rng=rng)                                        # caches
    api, _ = timed(lambda: fold.sample(count, rng=rng).fold_angles)
    stretch = fold.stretch

    def core():
        beta = stretch.draw(rng.random((2 * len(fold.tree.triangles) + 1, count)))
        signs = rng.choice(np.array([-1, 1], dtype=np.int8), size=(count, fold.n - 2))
        points = kinematics.crease_directions(fold.tree, stretch.lengths(beta), signs)
        return kinematics.fold_angles(points)
    kernel, _ = timed(core)
    loop, _ = timed(lambda: [fold.sample(1, rng=rng).fold_angles for _ in range(LOOP_SAMPLES)])
    return {'n': fold.n, 'count': count, 'api_per_sample_s': api / count,
            'core_per_sample_s': kernel / count, 'loop_per_sample_s': loop / LOOP_SAMPLES}


def _goals(fold: SingleVertexFold, rng: np.random.Generator) -> List[FoldAngleGoal]:
    rho = fold.sample(GOALS, rng=rng).fold_angles
    creases = rng.choice(fold.n, size=2 * GOALS, replace=False)
    return ([FoldAngleGoal({int(c): float(rho[k, c])}) for k, c in enumerate(creases[:GOALS])]
            + [FoldAngleGoal({int(c): float(rng.uniform(-np.pi, np.pi))})
               for c in creases[GOALS:]])


def attempt(action: Callable[[], object]) -> Tuple[float, bool]:
    """Wall time of one request, s, and whether it succeeded (not a PlanningError)."""
    start = time.perf_counter()
    try:
        action()
        return time.perf_counter() - start, True
    except PlanningError:
        return time.perf_counter() - start, False


def goal_row(n: int, rng: np.random.Generator) -> Dict[str, float]:
    """Wall times of fold-angle goals on a developable and a conical fold of n creases."""
    times, met = [], 0
    for developable in (True, False):
        fold = convex_fold(n, rng, developable)
        sample = fold.sample(1, rng=rng)[0]
        starts = [(sample.diagonals, sample.signs)]
        if developable:
            flat = fold.flat()
            starts.append((flat.diagonals, np.where(flat.signs == 0, 1, flat.signs)))
        for start in starts:
            for goal in _goals(fold, rng):
                seconds, ok = attempt(lambda: solve_fold_angles(fold, goal, *start))
                times.append(seconds)
                met += ok
    return {'n': n, 'goals': len(times), 'met': met, 'median_s': float(np.median(times)),
            'max_s': float(np.max(times))}


def _steps(alpha: np.ndarray) -> List[Tuple[str, Callable[[], object]]]:
    """The operations on a fresh fold of sector angles ``alpha``, in order (each may use
    the results of those before)."""
    n = len(alpha)
    held: Dict[str, object] = {}

    def goal():
        start = held['start']
        solve_fold_angles(held['fold'], FoldAngleGoal({n // 2: 0.4}), start.diagonals,
                          start.signs)

    def plan_flat():
        near = solve_fold_angles(held['fold'], FoldAngleGoal({n // 2: 0.05}), *held['flat'])
        plan(held['fold'], near[:2], 'flat', physical=False)

    return [('construct', lambda: held.update(fold=SingleVertexFold(alpha))),
            ('stretch.ranges', lambda: held['fold'].stretch.ranges),
            ('chebyshev_center', lambda: held['fold'].stretch.chebyshev_center),
            ('sample(1)', lambda: held.update(start=held['fold'].sample(1, rng=0)[0])),
            ('forward', lambda: held['fold'].forward(held['start'].diagonals,
                                                     held['start'].signs).fold_angles),
            ('flat()', lambda: held.update(flat=_flat_pair(held['fold']))),
            ('fold-angle goal', goal), ('plan to flat (linkage)', plan_flat)]


def operations(rng: np.random.Generator) -> Dict[str, Dict[str, float]]:
    """Wall time (s) and traced peak memory (MB) of each operation at MAX_CREASES: timed
    on one fresh fold, traced on another (tracemalloc slows numpy down)."""
    alpha = convex_fold(budget.MAX_CREASES, rng, True).sector_angles
    out = {name: {'s': timed(action)[0]} for name, action in _steps(alpha)}
    for name, action in _steps(alpha):
        tracemalloc.start()
        action()
        out[name]['peak_mb'] = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    return out


def _flat_pair(fold: SingleVertexFold):
    flat = fold.flat()
    return flat.diagonals, np.where(flat.signs == 0, 1, flat.signs)


def run(rng: np.random.Generator) -> Dict[str, object]:
    """Scale figures (seconds, MB); prints progress."""
    results: Dict[str, object] = {'sampling': [], 'goals': []}
    for n in SIZES:
        results['sampling'].append(sampling_row(convex_fold(n, rng, True), rng))
        results['goals'].append(goal_row(n, rng))
        print(f'scale n = {n} done', flush=True)
    results['operations'] = operations(rng)
    return results


def table(results: Dict[str, object]) -> str:
    """Markdown tables of ``run``'s figures."""
    us = 1e6
    lines = ['| sampling, n | batch | fold.sample(count).fold_angles per sample | core kernels '
             'on the batch | API / core | fold.sample(1) in a loop, per sample | loop / API |',
             '|---|---|---|---|---|---|---|']
    for r in results['sampling']:
        lines.append(f"| {r['n']} | {r['count']} | {r['api_per_sample_s'] * us:.1f} us | "
                     f"{r['core_per_sample_s'] * us:.1f} us | "
                     f"{r['api_per_sample_s'] / r['core_per_sample_s']:.2f} | "
                     f"{r['loop_per_sample_s'] * us:.0f} us | "
                     f"{r['loop_per_sample_s'] / r['api_per_sample_s']:.0f}x |")
    base = results['goals'][0]['median_s']
    lines += ['', '| fold-angle goals, n | goals (met) | median | worst | median / n = 100 |',
              '|---|---|---|---|---|']
    for r in results['goals']:
        lines.append(f"| {r['n']} | {r['goals']} ({r['met']}) | {r['median_s'] * 1e3:.0f} ms | "
                     f"{r['max_s'] * 1e3:.0f} ms | {r['median_s'] / base:.1f} |")
    lines += ['', f'| at n = {budget.MAX_CREASES} | wall time | traced peak |', '|---|---|---|']
    for name, r in results['operations'].items():
        lines.append(f"| {name} | {r['s'] * 1e3:.0f} ms | {r['peak_mb']:.1f} MB |")
    return '\n'.join(lines)


if __name__ == '__main__':
    print(table(run(np.random.default_rng(2026))))
