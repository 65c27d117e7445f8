"""Configurations of a crease pattern meeting fold-angle goals: a start from vertex to
vertex along the interior-vertex graph, then the coupled solve.

The start walks the graph breadth-first from the vertices with driven creases: each vertex
is solved alone (single-vertex inverse kinematics that keeps its assignment and does not
penetrate, :func:`~fold_planner.planning.goals.goal_state`) for its driven creases and the
crease it was reached by, at the fold angle its neighbour gave it.  On a forest that is
already a configuration; creases that close cycles are then met by
:meth:`CoupledPattern.solve <fold_planner.patterns.coupled.CoupledPattern.solve>`.  Each try
draws its single-vertex seeds afresh; the answer is the first whose equations all hold to
``system.tolerance``, or an honest outcome with the least residual found.
"""

from typing import Dict, List, Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import (FoldInputError, GoalUnreachableError, PlanningError,
                                 SuperSingularError)
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.crease_pattern import ear_tree
from fold_planner.patterns.flat_lock import FlatLock, flat_lock
from fold_planner.patterns.pattern_charts import charted_start
from fold_planner.planning.goals import goal_state
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.simplex.sampling import random_signs
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import TOLERANCE

#: Fresh starts tried before a goal is reported unreachable.
TRIES = 8
#: rad: a crease the coupled solve leaves at most this far on the wrong side of its
#: assignment is held flat and the solve repeated, at most ``HOLDS`` times: fold-angle
#: starts keep such creases at their bound, and the solve moves them by about the start's
#: residual.
HELD, HOLDS = 1e-4, 2
#: Decimals (rad) to which a vertex's start goal is the same as one already solved: the
#: start is then reused (the coupled solve corrects the difference).
START_DIGITS = 9


def _order(system: CoupledPattern, first: List[int]) -> List[Tuple[int, int]]:
    """``(vertex, edge it is reached by or -1)`` breadth-first, from ``first`` then every
    other component."""
    pattern = system.pattern
    neighbours: Dict[int, List[Tuple[int, int]]] = {k: [] for k in range(len(pattern.vertices))}
    for e, (u, v) in zip(pattern.shared.tolist(), pattern.shared_ends.tolist()):
        neighbours[u].append((v, e))
        neighbours[v].append((u, e))
    seen, out = set(), []
    for root in first + list(range(len(pattern.vertices))):
        if root in seen:
            continue
        seen.add(root)
        queue = [(root, -1)]
        for k, via in queue:
            out.append((k, via))
            for w, e in neighbours[k]:
                if w not in seen:
                    seen.add(w)
                    queue.append((w, e))
    return out


def _vertex_start(fold: SingleVertexFold, goal: Dict[int, float],
                  rng: np.random.Generator) -> Deformations:
    """A deformation of one vertex meeting ``goal`` (crease -> rad) that keeps its
    assignment: solved in a chart where the goal's creases are ears when they are pairwise
    apart (their fold angles then pin ear diagonals: no iteration), from flat (the least
    fold), read back in the vertex's own tree; flat when there is no goal."""
    if not goal:
        return fold.flat()
    creases = sorted(goal)
    apart = not any((i + 1) % fold.n in goal for i in creases)   # no two adjacent, mod n
    chart = fold.with_tree(ear_tree(fold.n, creases)) if apart and fold.n > 3 else fold
    state = goal_state(chart, FoldAngleGoal(goal), chart.flat(), rng)[0]
    if chart is fold:
        return state
    return fold.configuration(state.crease_directions, state.fold_angles)


def start_state(system: CoupledPattern, driven: Dict[int, float],
                rng: np.random.Generator) -> Tuple[np.ndarray, List[np.ndarray]]:
    """Stacked diagonals and per-vertex signs (``+-1``) of a start (module docstring).

    Raises
    ------
    GoalUnreachableError, SuperSingularError
        A vertex cannot meet its driven creases or the angle its neighbour gave it.
    """
    pattern = system.pattern
    first = [system.seen[e][0][0] for e in driven]
    known = dict(driven)
    betas: Dict[int, np.ndarray] = {}
    signs: Dict[int, np.ndarray] = {}
    solved: Dict[tuple, Deformations] = {}      # a tessellation repeats its vertices
    for k, via in _order(system, first):
        budget.check()
        vertex = pattern.vertices[k]
        goal = {i: known[e] for i, e in enumerate(vertex.edges.tolist())
                if e in known and (e in driven or e == via)}
        fold = vertex.fold
        key = (fold.sector_angles.tobytes(), fold.assignment, fold.tree.spec,
               tuple(sorted((i, round(a, START_DIGITS)) for i, a in goal.items())))
        if key not in solved:
            solved[key] = _vertex_start(fold, goal, rng)
        state = solved[key]
        betas[k] = state.diagonals
        either = random_signs(rng, state.signs.shape)          # flat triangles: either way
        signs[k] = np.where(state.signs == 0, either, state.signs).astype(np.int8)
        for i, e in enumerate(vertex.edges.tolist()):
            known.setdefault(e, float(state.fold_angles[i]))
    order = range(len(pattern.vertices))
    x = np.concatenate([betas[k] for k in order]) if betas else np.zeros(0)
    return x, [signs[k] for k in order]


def wrong_side(pattern, state: PatternState) -> np.ndarray:
    """How far every crease (C,) of ``state`` is on the wrong side of its assignment, rad
    (0 where M <= 0 <= V holds)."""
    rho = state.fold_angles[pattern.creases]
    letters = pattern.doc.edges_assignment[pattern.creases]
    return np.where(letters == 'M', np.maximum(rho, 0.0),
                    np.where(letters == 'V', np.maximum(-rho, 0.0), 0.0))


def off_assignment(pattern, state: PatternState) -> str:
    """The first crease of ``state`` on the wrong side of its assignment (M <= 0 <= V, to
    ``TOLERANCE``), or ''."""
    hit = np.flatnonzero(wrong_side(pattern, state) > TOLERANCE)
    if not hit.size:
        return ''
    e = int(pattern.creases[hit[0]])
    at = [v.vertex for v in pattern.vertices if e in v.edges]
    where = f' (at interior {"vertices" if len(at) > 1 else "vertex"} ' \
        f'{" and ".join(map(str, at))})' if at else ' (a hinge)'
    return (f'edge {e} ({pattern.doc.edges_assignment[e]}) reaches '
            f'{np.degrees(state.fold_angles[e]):+.3f} deg{where}')


def kept_solve(system: CoupledPattern, x: np.ndarray, signs, driven: Dict[int, float]
               ) -> Tuple[np.ndarray, np.ndarray]:
    """:meth:`CoupledPattern.solve` from ``x``; creases it leaves at most ``HELD`` rad on
    the wrong side of their assignment are then held flat (driven to 0) and it solves again
    (at most ``HOLDS`` times).  ``(x, r)`` as the solve's."""
    x, r = system.solve(x, signs, driven)
    for _ in range(HOLDS):
        if not np.max(np.abs(r), initial=0.0) <= system.tolerance:
            break
        over = wrong_side(system.pattern, system.quick_state(x, signs))
        if not over.max(initial=0.0) > TOLERANCE or over.max() > HELD:
            break
        near = system.pattern.creases[over > TOLERANCE].tolist()
        driven = {**driven, **{e: 0.0 for e in near if e in system.seen}}
        x, r = system.solve(x, signs, driven)
    return x, r


def solve_pattern(system: CoupledPattern, driven: Dict[int, float], rng=0,
                  tries: int = TRIES, charted: bool = False) -> PatternState:
    """A configuration whose shared creases agree, whose driven creases (FOLD edge -> rad)
    have their angles and which keeps the assignment, every vertex inside its DStretch.

    Tries alternate the vertex-by-vertex start (:func:`start_state`) and a start from a
    fold-angle solution in charts regular there
    (:func:`~fold_planner.patterns.pattern_charts.charted_start`), or take the latter
    alone when ``charted`` (the former solves every vertex's own goal, which takes seconds
    at a vertex of degree 8 with several creases given): the state's
    :attr:`~PatternState.system` may then be another chart of the pattern than ``system``.

    Raises
    ------
    GoalUnreachableError
        No try met the equations to ``system.tolerance`` and kept the assignment (M <= 0
        <= V); the message gives the least residual found (rad), why every try failed at
        a vertex, or a crease a configuration found has on the wrong side.
    """
    rng = np.random.default_rng(rng)
    for e in driven:
        if e not in system.seen:
            raise FoldInputError(f'driven: edge {e} is no crease at an interior vertex (a '
                                 'hinge between boundary vertices is set, not solved)')
    best, why, off = np.inf, None, ''
    for attempt in range(tries):
        try:
            charts, x0, signs = (system,) + start_state(system, driven, rng) \
                if attempt % 2 == 0 and not charted else charted_start(system, driven, rng)
        except (PlanningError, SuperSingularError, FoldInputError) as err:
            why = err                   # FoldInputError: a start that misses its sectors
            continue
        x, r = kept_solve(charts, x0, signs, driven)
        miss = float(np.max(np.abs(r), initial=0.0))
        if miss <= system.tolerance:
            state = charts.state(x, signs)
            if state.coupling_residual <= system.tolerance:
                off = off_assignment(system.pattern, state)
                if not off:
                    return state
                continue
            miss = state.coupling_residual
        best = min(best, miss)
    detail = f'the least residual found is {best:.3g} rad' if np.isfinite(best) else \
        f'no start: {why}' if why is not None else ''
    if off:
        detail += ('; ' if detail else '') + f'a configuration found breaks the assignment: {off}'
    raise GoalUnreachableError(f'goal: no configuration meets it, closes every vertex and '
                               f'keeps the assignment in {tries} tries ({detail})')


#: rad: how far from flat :func:`dof_at_flat` drives a crease.
NEAR_FLAT = 1e-3


def dof_at_flat(system: CoupledPattern, rng=0, creases: int = 3) -> Optional[int]:
    """Degrees of freedom next to the flat state (:func:`freedom_at_flat`'s first)."""
    return freedom_at_flat(system, rng, creases)[0]


def freedom_at_flat(system: CoupledPattern, rng=0, creases: int = 3
                    ) -> Tuple[Optional[int], FlatLock]:
    """Degrees of freedom next to the flat state, and what is proved about leaving it:
    :meth:`CoupledPattern.freedom` of the first configuration found with one crease (of one
    of the first ``creases`` vertices, the first that no stuck vertex holds:
    :func:`~fold_planner.patterns.flat_lock.flat_lock`) at ``NEAR_FLAT`` rad on the side of
    its assignment; where none is found, 0 for a pattern proved locked at flat (the search
    over branches run only then), else None (no claim either way)."""
    pattern = system.pattern
    lock = flat_lock(pattern, system.tolerance, whole=False)
    for e in [next((int(e) for e in v.edges if int(e) not in lock.held), -1)
              for v in pattern.vertices[:creases]]:
        if e < 0:
            continue
        side = -1.0 if pattern.doc.edges_assignment[e] == 'M' else 1.0
        try:
            state = solve_pattern(system, {e: side * NEAR_FLAT}, rng, tries=2)
        except GoalUnreachableError:
            continue
        return state.system.freedom(state), lock
    if not pattern.vertices:
        return len(system.hinges()), lock
    lock = flat_lock(pattern, system.tolerance)
    return (0 if lock.locked else None), lock
