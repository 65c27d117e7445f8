"""Per-configuration charts of a crease pattern: every interior vertex over a construction
tree whose diagonals keep away from 0 and pi where the pattern is (DESIGN.md section 3,
"Super-singular deformations").

A vertex with creases that run on straight through it (a degree-4 cross, the waterbomb's
base centres, the degree-8 vertices of a square grid with diagonals) has chords of pi in
the flat state.  When the sheet folds about such a line, the chord along it stays at pi,
and a tree with that chord as a diagonal does not determine the vertex: the two halves
turn freely about the line, so the coupled solve in that chart cannot describe the fold.
The tree chosen for the flat pattern cannot know which lines will fold; a configuration
does.  :func:`charts_at` keeps every vertex whose tree is at least ``KEEP`` rad from 0 and
pi there and gives every other vertex the triangulation whose diagonals stay farthest from
0 and pi (:func:`~fold_planner.simplex.charts.chart_for`); :func:`recharted` carries a
state into those charts, checking that its fold angles are kept.
"""

from typing import Dict, List, Optional, Tuple

import numpy as np

from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.joint_start import bounded_start, vertex_directions, vertex_start
from fold_planner.simplex.charts import chart_for, pair_margins, tree_margin
from fold_planner.simplex.kinematics import wrap

#: rad: a vertex's tree is kept while all its diagonals are this far from 0 and pi.
KEEP = 1e-3
#: rad: the fold angles of a state carried into other charts must be kept to this.
KEPT = 1e-9


def margin(state: PatternState) -> float:
    """How far the diagonals of ``state`` are from 0 and pi, rad (inf without any)."""
    x = np.concatenate(state.diagonals) if state.diagonals else np.zeros(0)
    return float(np.min(np.minimum(x, np.pi - x), initial=np.inf))


def charts_at(system: CoupledPattern, rho: np.ndarray) -> CoupledPattern:
    """``system``, or a system over the same pattern with the vertices whose trees come
    within ``KEEP`` of 0 or pi at crease angles ``rho`` (C,) in better charts."""
    pattern = system.pattern
    folds = []
    for vertex, points in zip(pattern.vertices, vertex_directions(pattern, rho)):
        fold = vertex.fold
        if tree_margin(fold.tree, points) < KEEP:
            fold = chart_for(fold, [points], pair_margins(points))[0]
        folds.append(fold)
    if all(f is v.fold for f, v in zip(folds, pattern.vertices)):
        return system
    return CoupledPattern(pattern.with_folds(folds), system.tolerance)


def recharted(state: PatternState, ahead: Optional[np.ndarray] = None,
              rng: np.random.Generator = None) -> PatternState:
    """``state`` in the charts of :func:`charts_at`, or ``state`` itself when its charts
    are kept or carrying it over would change a fold angle by more than ``KEPT``.

    Parameters
    ----------
    state : PatternState
    ahead : ndarray, shape (E,), optional
        Fold angles (rad, by FOLD edge) the motion is heading for, which need not close:
        a triangle singular at ``state`` in the new charts takes its sign there.
    rng : numpy.random.Generator, optional
        Signs of triangles singular at both.
    """
    system = state.system
    creases = system.pattern.creases
    rho = state.fold_angles[creases]
    charts = charts_at(system, rho)
    if charts is system:
        return state
    rng = np.random.default_rng(0) if rng is None else rng
    x, signs = vertex_start(charts, rho, 0.0, rng,
                            ahead=None if ahead is None else ahead[creases])
    hinges = {e: float(state.fold_angles[e]) for e in system.hinges().tolist()}
    moved = charts.state(x, signs, hinges)
    if np.max(np.abs(wrap(moved.fold_angles - state.fold_angles)), initial=0.0) > KEPT:
        return state
    return moved


def charted_start(system: CoupledPattern, driven: Dict[int, float], rng: np.random.Generator
                  ) -> Tuple[CoupledPattern, np.ndarray, List[np.ndarray]]:
    """A start of the coupled solve from a fold-angle solution
    (:func:`~fold_planner.patterns.joint_start.bounded_start`) in charts regular there: the
    charts' system, stacked diagonals, per-vertex signs (a singular triangle's from the
    fold twice as far).

    Raises
    ------
    GoalUnreachableError
        The fold-angle solve did not close.
    """
    rho, closure = bounded_start(system, driven, rng)
    charts = charts_at(system, rho)
    return (charts,) + vertex_start(charts, rho, closure, rng, ahead=2 * rho)
