"""Crease patterns with many vertices against the joint-angle baseline, same run.

* **Solve**: time to a configuration closed at every vertex with one driven crease at
  1 rad (Miura-ori of 11x11 cells of 2x2 panels, 441 vertices: the size of the issue's
  reference, 1323 equations in the baseline; the waterbomb tessellation 10x10, 266 degree-6
  vertices, 798 equations), ours
  (:func:`solve_pattern`: every vertex in its DStretch, closure exact by construction, the
  shared creases solved) against the fold-angle solver
  :class:`~fold_planner.patterns.joint_angles.JointAngleSolver` (Newton on the crease
  angles to a closure of 1e-10).  Both are checked independently: the closure of the
  panels placed from the fold angles (``pattern_kinematics.closure_residual``, m) and the
  assignment.
* **Exact draws** of the bird-base-like tree (every shared crease an exact coupling): a
  configuration with no equation solving (:class:`ExactForest`), its measured coupling
  residual, beside the solves above on the same pattern.
* **Plan**: flat to 120 deg on one valley crease of a Miura-ori of 10x10 panels (81
  vertices) and of 10x10 cells (20x20 panels, 361 vertices)
  (:func:`plan_motion`: assignment, +-pi, penetration checked, timed) against the
  baseline's continuation (the driven crease in the same steps, Newton from the last
  point), which checks nothing.  Large patterns test penetration compiled: numba's
  start-up, paid once per process, is measured apart in a fresh process (the plans run
  after it, as in a running node).
"""

import time
from typing import Dict

import numpy as np

from common import fresh_process, seconds as median_seconds
from fold_planner.errors import PlanningError
from fold_planner.patterns import pattern_kinematics as pk
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.exact_forest import exact_forest
from fold_planner.patterns.generators import bird_tree, miura, waterbomb
from fold_planner.patterns.joint_angles import JointAngleSolver
from fold_planner.patterns.pattern_motion import plan_motion
from fold_planner.patterns.pattern_solve import solve_pattern

#: name, generator, arguments, timed runs.
PATTERNS = (('Miura-ori 11x11 cells (22x22 panels)', miura, (22, 22), 3),
            ('waterbomb 10x10', waterbomb, (10, 10), 1),
            ('bird-base-like tree', bird_tree, (), 3))
#: Miura-ori plans: panels per side.
PLANS = (10, 20)
#: Exact draws timed.
DRAWS = 20
DRIVEN = 1.0
#: A fresh process loading the compiled penetration test (numba's cache warm).
STARTUP = ('import time; t = time.perf_counter(); from fold_planner.patterns import '
           'compiled_faces; compiled_faces.warm(); print(time.perf_counter() - t)')


def _startup() -> float:
    """Seconds for a fresh process to import numba and load the compiled penetration test."""
    return float(fresh_process(STARTUP)[0])


def _checked(pattern, fold_angles: np.ndarray) -> Dict[str, object]:
    """Closure of the placed panels (m) and the assignment of fold angles by FOLD edge."""
    tree = pk.panel_tree(pattern)
    rot, shift = pk.panel_poses(pattern, fold_angles, tree)
    rho = fold_angles[pattern.creases]
    letters = pattern.doc.edges_assignment[pattern.creases]
    return {'closure_m': float(pk.closure_residual(pattern, fold_angles, tree, rot, shift)),
            'assignment_kept': bool(np.all(rho[letters == 'M'] <= 1e-9)
                                    and np.all(rho[letters == 'V'] >= -1e-9))}


def _valley(pattern) -> int:
    letters = pattern.doc.edges_assignment
    return int(next(e for e in pattern.creases if letters[e] in 'VU'))


def _ours(pattern, edge: int):
    """Our solve from scratch (the coupled system built too): the state, or the error."""
    try:
        return solve_pattern(CoupledPattern(pattern), {edge: DRIVEN}, rng=0)
    except PlanningError as err:
        return err


def _solve(pattern, repeat: int) -> Dict[str, object]:
    """Ours and the baseline on one pattern, each from scratch, median of ``repeat``."""
    edge = _valley(pattern)
    found = _ours(pattern, edge)
    seconds = median_seconds(lambda: _ours(pattern, edge), repeat)
    ours = {'seconds': seconds, 'solved': False, 'why': str(found)} \
        if isinstance(found, PlanningError) else \
        {'seconds': seconds, 'solved': True, **_checked(pattern, found.fold_angles)}
    out = JointAngleSolver(pattern).solve({edge: DRIVEN})
    seconds = median_seconds(lambda: JointAngleSolver(pattern).solve({edge: DRIVEN}), repeat)
    rho = np.zeros(len(pattern.doc.edges_vertices))
    rho[pattern.creases] = out['fold_angles']
    theirs = {'seconds': seconds, 'solved': out['skew_residual'] <= 1e-10,
              'iterations': out['iterations'], 'false_closure': out['false_closure'],
              **_checked(pattern, rho)}
    return {'vertices': len(pattern.vertices), 'creases': len(pattern.creases),
            'exact_draw': _exact(pattern),
            'equations_baseline': out['equations'],
            'exact_couplings': pattern.exact_couplings,
            'numerical_couplings': pattern.numerical_couplings, 'ours': ours,
            'baseline': theirs}


def _exact(pattern) -> object:
    """Seconds per exact draw (the sampler built once) and the largest coupling residual
    (rad) of the ``DRAWS`` draws that found signs for the assignment, or None when the
    pattern has numerical couplings."""
    system = CoupledPattern(pattern)
    forest = exact_forest(system)
    if forest is None:
        return None
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    drawn = [forest.draw(rng) for _ in range(DRAWS)]
    states = [system.state(*found) for found in drawn if found is not None]
    return {'seconds': (time.perf_counter() - start) / DRAWS,
            'residual': max((s.coupling_residual for s in states), default=float('nan'))}


def _plan(rows: int) -> Dict[str, object]:
    """Flat to 120 deg on a Miura-ori, ours and the baseline's continuation."""
    pattern = crease_pattern(read_fold(miura(rows, rows)))
    edge, goal = _valley(pattern), np.radians(120.0)
    start = time.perf_counter()
    motion = plan_motion(pattern, {edge: goal})
    ours = time.perf_counter() - start
    baseline = JointAngleSolver(pattern)
    steps = len(motion.states) - 1
    start = time.perf_counter()
    rho, worst = None, 0.0
    for k in range(1, steps + 1):
        out = baseline.solve({edge: goal * k / steps}, start=rho)
        rho, worst = out['fold_angles'], max(worst, out['skew_residual'])
    theirs = time.perf_counter() - start
    final = np.zeros(len(pattern.doc.edges_vertices))
    final[pattern.creases] = rho
    return {'rows': rows, 'points': len(motion.states), 'ours_s': ours,
            'target_error': motion.target_error, 'duration_s': motion.duration,
            'baseline_s': theirs, 'baseline_worst_residual': worst,
            'baseline_end': _checked(pattern, final)}


def run() -> Dict[str, object]:
    """Every figure (seconds, m); prints progress."""
    small = crease_pattern(read_fold(miura(2, 2)))
    solve_pattern(CoupledPattern(small), {_valley(small): 0.3})       # warm the caches
    results: Dict[str, object] = {'compiled_startup_s': _startup()}
    from fold_planner.patterns import compiled_faces
    compiled_faces.warm()                                   # numba's start-up, timed apart
    for name, make, args, repeat in PATTERNS:
        results[name] = _solve(crease_pattern(read_fold(make(*args))), repeat)
        print(f'patterns: {name} done', flush=True)
    for rows in PLANS:
        results[f'plan Miura-ori {rows}x{rows}'] = _plan(rows)
        print(f'patterns: plan {rows}x{rows} done', flush=True)
    return results


def _cell(side: Dict[str, object]) -> str:
    if not side['solved']:
        return f"{side['seconds'] * 1e3:.0f} ms, not solved"
    return (f"{side['seconds'] * 1e3:.0f} ms, closure {side['closure_m']:.1e} m, "
            f"assignment {'kept' if side['assignment_kept'] else 'broken'}")


def table(results: Dict[str, object]) -> str:
    """Markdown tables of :func:`run`."""
    lines = ['| pattern | vertices / creases / baseline equations | couplings exact / '
             'numerical | ours | joint-angle Newton | baseline / ours |',
             '|---|---|---|---|---|---|']
    for name, *_ in PATTERNS:
        r = results[name]
        ratio = r['baseline']['seconds'] / r['ours']['seconds']
        lines.append(f"| {name} | {r['vertices']} / {r['creases']} / "
                     f"{r['equations_baseline']} | {r['exact_couplings']} / "
                     f"{r['numerical_couplings']} | {_cell(r['ours'])} | "
                     f"{_cell(r['baseline'])} | {ratio:.2f}x |")
    for name, *_ in PATTERNS:
        draw = results[name]['exact_draw']
        if draw is not None:
            lines.append(f"| {name}, exact draw (no equation solving) | | | "
                         f"{draw['seconds'] * 1e3:.1f} ms, coupling residual "
                         f"{draw['residual']:.1e} rad | | |")
    lines += ['', '| plan | points | ours (checked, timed) | baseline continuation | '
              'baseline / ours |', '|---|---|---|---|---|']
    for rows in PLANS:
        p = results[f'plan Miura-ori {rows}x{rows}']
        lines.append(f"| Miura-ori {rows}x{rows} panels, flat to 120 deg | {p['points']} | "
                     f"{p['ours_s']:.2f} s | {p['baseline_s']:.2f} s, assignment at the end "
                     f"{'kept' if p['baseline_end']['assignment_kept'] else 'broken'} | "
                     f"{p['baseline_s'] / p['ours_s']:.2f}x |")
    lines += ['', f"Compiled penetration test, start-up of a fresh process (numba, cache warm): "
              f"{results['compiled_startup_s']:.2f} s"]
    return '\n'.join(lines)


if __name__ == '__main__':
    print(table(run()))
