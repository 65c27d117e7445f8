"""Per-configuration charts of a crease pattern: every interior vertex over a construction
tree with room where the pattern is (DESIGN.md section 3, "Super-singular deformations").

A vertex with creases that run on straight through it (a degree-4 cross, the waterbomb's
base centres, the degree-8 vertices of a square grid with diagonals) has chords of pi in
the flat state.  When the sheet folds about such a line, the chord along it stays at pi,
and a tree with that chord as a diagonal does not determine the vertex: the two halves
turn freely about the line, so the coupled solve in that chart cannot describe the fold.
A tree triangle whose three creases lie in one plane (a crease held flat between two
others) puts the state on a face of DStretch, where the fold angles go like the square
root of a diagonal and the solve's Gauss-Newton steps stop.  The tree chosen for the flat
pattern cannot know which lines will fold or stay flat; a configuration does.

A tree's *room* at a configuration (:func:`room`) is the least of its diagonals' distances
from 0 and pi and of its triangles' volumes.  :func:`charts_at` keeps every vertex whose
tree has ``KEEP`` of room there and gives every other vertex the triangulation with the
most room (by the max-min dynamic programme of
:func:`~fold_planner.simplex.charts.best_triangulation`, diagonals and triangles weighed);
:func:`recharted` carries a state into those charts, checking that its fold angles are
kept.
"""

from typing import Dict, List, Optional, Tuple

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.geometry.spherical import unit
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.joint_start import bounded_start, vertex_directions, vertex_start
from fold_planner.simplex.charts import best_triangulation, chart_for, pair_margins, tree_margin
from fold_planner.simplex.kinematics import wrap
from fold_planner.systems.vertex_fold import SingleVertexFold

#: A vertex's tree is kept while its room (:func:`room`) is at least ``KEEP``, or when
#: another has less than ``BETTER`` times its room.
KEEP, BETTER = 1e-3, 2.0
#: Room below which every triangulation of a vertex is degenerate (all its creases nearly
#: in one plane): its chart is then the one whose diagonals stay farthest from 0 and pi.
FLAT = 1e-6
#: rad: the fold angles of a state carried into other charts must be kept to this.
KEPT = 1e-9
#: rad: a vertex with a crease folded by more than this may have a better chart.
FOLDED = 1e-9


def _volumes(points: np.ndarray):
    """``(i, j, k) -> |det|`` of the unit directions of creases ``i, j, k`` (``points``
    (n, 3)), for broadcast index arrays."""
    p = unit(points)
    return lambda i, j, k: np.abs(np.sum(p[i] * np.cross(p[j], p[k]), axis=-1))


def room(tree, points: np.ndarray) -> float:
    """How far a tree is from degenerate at crease directions ``points`` (n, 3): the least
    of its diagonals' distances from 0 and pi (rad; super-singular at 0) and of its
    triangles' volumes ``|det|`` (singular at 0: the state is on a face of DStretch, where
    the coupled solve's Gauss-Newton does not go and a crease folds as the square root of
    a diagonal)."""
    return min(tree_margin(tree, points),
               float(np.min(_volumes(points)(*tree.triangles.T), initial=np.inf)))


def _chart(fold: SingleVertexFold, points: np.ndarray) -> SingleVertexFold:
    """``fold`` when its room at crease directions ``points`` (n, 3) is at least ``KEEP``,
    else the triangulation with the most room (if ``BETTER``), or, at a vertex with no room
    in any, the one whose diagonals stay farthest from 0 and pi."""
    own = room(fold.tree, points)
    if own >= KEEP:
        return fold
    margins = pair_margins(points)
    value, triangles = best_triangulation(margins.matrix(), _volumes(points))
    if value < FLAT:
        return chart_for(fold, [points], margins)[0]
    return fold.with_tree([sorted(t) for t in triangles]) if value > BETTER * own else fold


def charts_at(system: CoupledPattern, rho: np.ndarray,
              only: Optional[np.ndarray] = None) -> CoupledPattern:
    """``system``, or a system over the same pattern with the vertices whose trees have
    less than ``KEEP`` of room at crease angles ``rho`` (C,) in better charts
    (:func:`_chart`); ``only`` (bool (V,)): the vertices to look at (all by default)."""
    pattern = system.pattern
    only = np.ones(len(pattern.vertices), bool) if only is None else only
    if not only.any():
        return system
    folds = [_chart(v.fold, points) if look else v.fold for v, points, look in
             zip(pattern.vertices, vertex_directions(pattern, rho), only)]
    if all(f is v.fold for f, v in zip(folds, pattern.vertices)):
        return system
    return CoupledPattern(pattern.with_folds(folds), system.tolerance)


def crowded(state: PatternState) -> np.ndarray:
    """The vertices (bool (V,)) of ``state`` whose trees may have less than ``KEEP`` of
    room, from its diagonals alone: a diagonal within ``KEEP`` of 0 or pi, or a slack of
    DStretch below ``KEEP ** 2`` (a triangle that close to flat has about the square root
    of its slack as volume); a vertex with no crease folded has no better chart."""
    system = state.system
    x = state.stacked
    diagonal, row, crease, edges = system.owners
    least = np.full(len(system.pattern.vertices), np.inf)
    np.minimum.at(least, diagonal, np.minimum(x, np.pi - x) / KEEP)
    np.minimum.at(least, row, (system.b - system.a @ x) / KEEP ** 2)
    folded = np.zeros(len(least))
    np.maximum.at(folded, crease, np.abs(state.fold_angles[edges]))
    return (least < 1.0) & (folded > FOLDED)


def recharted(state: PatternState, ahead: Optional[np.ndarray] = None,
              rng: Optional[np.random.Generator] = None) -> PatternState:
    """``state`` in the charts of :func:`charts_at` (for its :func:`crowded` vertices), or
    ``state`` itself when its charts are kept or carrying it over would change a fold angle
    by more than ``KEPT``.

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
    charts = charts_at(system, state.fold_angles[system.pattern.creases], crowded(state))
    if charts is system:
        return state
    moved = carried(state, charts, np.random.default_rng(0) if rng is None else rng,
                    ahead=ahead)
    return state if moved is None else moved


def carried(state: PatternState, charts: CoupledPattern, rng: np.random.Generator,
            ahead: Optional[np.ndarray] = None,
            like: Optional[List[np.ndarray]] = None) -> Optional[PatternState]:
    """``state`` in the charts ``charts`` (another system of its pattern) from its panels
    placed in 3D, its hinges kept; a triangle singular there signed by its orientation at
    ``ahead`` (fold angles (E,)), else by ``like`` (per-vertex signs), else by ``rng``.
    None when a fold angle would change by more than ``KEPT`` (the charts do not place it)
    or the placed panels miss a sector angle."""
    creases = charts.pattern.creases
    try:
        x, signs = vertex_start(charts, state.fold_angles[creases], 0.0, rng, like=like,
                                ahead=None if ahead is None else ahead[creases])
    except FoldInputError:              # it does not close in 3D: the path's checks say so
        return None
    hinges = {e: float(state.fold_angles[e]) for e in charts.hinges().tolist()}
    moved = charts.state(x, signs, hinges)
    kept = np.max(np.abs(wrap(moved.fold_angles - state.fold_angles)), initial=0.0) <= KEPT
    return moved if kept else None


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
