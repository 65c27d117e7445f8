"""Exact paths of all-exact patterns: straight legs in DStretch, and the detour that reaches
a full target whose straight path from flat breaks its M/V assignment.

A leg (:func:`exact_leg`) is :meth:`~fold_planner.patterns.exact_forest.ExactForest.segment`
in one stratum, sampled so that no crease turns by more than the resolution between two
points: no equation is solved, closure and the shared creases hold by construction.

Next to flat, the configurations of a stratum that keep an M/V assignment are a thin horn
about the second-order cone's directions (:class:`~fold_planner.patterns.flat_cone.
FlatCone`): on a bird-base tree, 5e-5 of random DStretch points 10% of the way from flat
keep it, 6.7% at full length.  The straight leg from flat to such a target leaves the horn
at once; a straight leg to it from a point further out often stays in.  :func:`detour`
joins a path from flat to a point ``P`` and a straight leg from ``P`` to an *end* in
``P``'s stratum, then the end's own legs to the target.  The points ``P``:

- on the straight leg from flat through an exact configuration next to a cone direction
  (one target crease driven, polished, placed by :func:`~fold_planner.patterns.
  joint_start.vertex_start` and :meth:`ExactForest.nearest`), extended while it keeps the
  assignment;
- on a path from flat driving one target crease alone
  (:func:`~fold_planner.patterns.pattern_path.fold_from_flat`), refined to the resolution.

The ends: the target; *crossings*, the point nearest the target of a facet of a vertex's
DStretch, where one of its triangles is flat, so that both of that triangle's signs give
one configuration, there the other stratum (where no horn of the target's own stratum is
found: a bird-base tree's centre may need to change the side of one internal triangle);
and points on the straight leg from each towards flat, as far as it keeps the assignment.

Cheap checks of the assignment at ``SAMPLES`` points of a leg pick ``P``; the path is then
checked as every path is (:func:`~fold_planner.patterns.pattern_path.chained`, ``kept``).
"""

from dataclasses import dataclass
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np
import scipy.sparse

from fold_planner import budget
from fold_planner.errors import PlanningError
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.exact_forest import ExactForest
from fold_planner.patterns.joint_start import (CLOSED, cone_of, polished, solver_of,
                                               vertex_start)
from fold_planner.patterns.pattern_charts import carried
from fold_planner.patterns.path_refinement import MARGIN, PASSES, largest_turn, resolved
from fold_planner.patterns.pattern_path import STEP, chained, fold_from_flat, kept
from fold_planner.simplex.kinematics import wrap
from fold_planner.simplex.polytope import nearest_l1
from fold_planner.systems.vertex_fold import SingleVertexFold

#: Points per resolution step of a leg's first pass, evenly in a parameter ``r`` whose
#: share of the way is ``r^2 (3 - 2 r)``: fold angles grow as the root of the distance from
#: flat, and from a facet where a triangle is flat, so they grow about evenly in ``r`` from
#: either end; the next passes are spaced by the turn seen.
DENSE = 2
#: Target creases (the largest first) whose cone direction, and whose path driven alone,
#: give the points tried; the first angle of a cone direction (rad).
LEADS, FIRST = 6, 0.01
#: The straight leg from flat through a point next to a cone direction is extended up to
#: these multiples of its length; points checked for the assignment on a leg.
REACH, SAMPLES = np.geomspace(1.0, 1e4, 40), 200
#: Steps of the straight leg from an end towards flat checked for the assignment, and the
#: shares of the part that keeps it where ends are added (:func:`_retracted`).
RETRACTION, RETRACTED = 20, np.array([0.25, 0.5, 0.75, 1.0])
#: rad: the largest difference of a crossing's configuration in its two strata (a facet
#: point met only to the LP's tolerance is off by about 4 sqrt(slack)).
FLIPPED = 1e-9
#: Largest fold angle (rad) on the wrong side of an M or V crease at a cheap check.
SIDE = 1e-9


def exact_leg(system: CoupledPattern, forest: ExactForest, start: PatternState,
              end: np.ndarray, signs: Sequence[np.ndarray], hinges: Dict[int, float],
              resolution: float) -> Optional[List[PatternState]]:
    """States of the exact leg from ``start`` (in ``system``'s charts) to stacked diagonals
    ``end`` (D,) in the strata ``signs`` (those of ``start`` unless it is flat or on a facet
    where those of its flat triangles differ), the hinges moving from their angles at
    ``start`` to ``hinges`` (FOLD edge -> rad), no crease turning by more than
    ``resolution`` (rad) between two: the first pass spaced again by the turn seen until it
    serves, then once more to as few points as serve; None when ``PASSES`` do not get
    there."""
    span = np.abs(wrap(system.state(end, signs, hinges).fold_angles - start.fold_angles)).max()
    root = np.linspace(0.0, 1.0, DENSE * (int(span / resolution) + 2))
    best = None
    for _ in range(PASSES + 1):
        states, turn = _sampled(system, forest, start, end, signs, hinges, root)
        if turn.max(initial=0.0) <= resolution:
            if best is not None and len(states) >= len(best):
                return best
            best = states
        elif best is not None:
            return best
        way = np.concatenate([[0.0], np.cumsum(turn.max(axis=1))])   # turned, rad
        root = np.interp(np.linspace(0.0, way[-1], int(np.ceil(
            way[-1] / (MARGIN * resolution))) + 1), way, root)
    return best


def _sampled(system: CoupledPattern, forest: ExactForest, start: PatternState,
             end: np.ndarray, signs: Sequence[np.ndarray], hinges: Dict[int, float],
             root: np.ndarray) -> Tuple[List[PatternState], np.ndarray]:
    """:func:`exact_leg`'s states at the parameters ``root`` (N,), and every crease's turn
    between two (N - 1, C), rad."""
    share = root ** 2 * (3.0 - 2.0 * root)
    states = system.states(forest.segment(start.stacked, end, share), signs, [
        {e: start.fold_angles[e] + f * (a - start.fold_angles[e]) for e, a in hinges.items()}
        for f in share])
    states[0] = start
    creases = system.pattern.creases
    return states, np.abs(wrap(np.diff([s.fold_angles[creases] for s in states], axis=0)))


@dataclass(frozen=True)
class _End:
    """Where the first leg of a detour may end: stacked diagonals ``x`` (D,) in the strata
    ``signs``, and the states after it to the target (empty for the target itself)."""

    x: np.ndarray
    signs: Tuple[np.ndarray, ...]
    tail: Tuple[PatternState, ...] = ()


def detour(system: CoupledPattern, forest: ExactForest, end: np.ndarray,
           signs: Sequence[np.ndarray], goal: Dict[int, float], resolution: float,
           physical: bool, rng: np.random.Generator) -> Optional[List[PatternState]]:
    """A checked path from flat to the exact configuration ``end`` (stacked diagonals, D)
    with ``signs`` of the full target ``goal`` (FOLD edge -> rad) by exact legs (see the
    module docstring), or None when no point tried serves."""
    hinges = {int(e): goal[int(e)] for e in system.hinges()}
    ends = [_End(end, tuple(signs))]
    ends += _crossings(system, forest, end, signs, hinges, resolution)
    ends += [e for near in ends for e in _retracted(system, forest, near, hinges, resolution)]
    wanted = [e.signs for e in ends]
    for before, led in _ways(system, forest, wanted, goal, resolution, physical, rng):
        states: Dict[Tuple[int, bytes], Optional[PatternState]] = {}
        for target in ends:
            path = _joined(system, forest, before, led, target, hinges, resolution, physical,
                           states)
            if path is not None:
                return path
    return None


def _here(system: CoupledPattern, state: PatternState, signs: Tuple[np.ndarray, ...]
          ) -> Optional[PatternState]:
    """``state`` in ``system``'s charts (a path from flat may change them: carried there,
    a singular triangle signed as in ``signs``; :func:`~fold_planner.patterns.
    pattern_charts.carried`), or None where they do not place it."""
    if state.system is system:
        return state
    return carried(state, system, np.random.default_rng(0), like=list(signs))


def _joined(system: CoupledPattern, forest: ExactForest, before: List[PatternState],
            led: Dict[int, float], target: _End, hinges: Dict[int, float], resolution: float,
            physical: bool, states: Dict[Tuple[int, bytes], Optional[PatternState]]
            ) -> Optional[List[PatternState]]:
    """The checked path along ``before`` (driving ``led``) to its last state in
    ``target``'s strata from which the exact leg to ``target`` keeps the assignment, then
    that leg and ``target.tail``; None where that path breaks a rule (or turns by more than
    ``resolution`` at a join) or no state serves.  ``states`` keeps :func:`_here` of each
    state of ``before`` by the strata asked for."""
    key = np.concatenate(target.signs).tobytes()
    for k in range(len(before) - 1, 0, -1):
        budget.check()
        if (k, key) not in states:
            states[k, key] = _here(system, before[k], target.signs)
        here = states[k, key]
        if here is None or not (_same(here.signs, target.signs)
                                and _keeps(system, forest, here.stacked, target.x,
                                           target.signs)):
            continue
        prefix = resolved(before[:k + 1], led, resolution)
        leg = None if prefix is None else exact_leg(system, forest, here, target.x,
                                                    target.signs, hinges, resolution)
        path = None if leg is None else _checked(
            system, prefix[:-1] + leg + list(target.tail[1:]), physical)
        creases = system.pattern.creases
        return path if path is not None and largest_turn(path, creases) <= resolution \
            else None
    return None


def _crossings(system: CoupledPattern, forest: ExactForest, end: np.ndarray,
               signs: Sequence[np.ndarray], hinges: Dict[int, float], resolution: float
               ) -> List[_End]:
    """Ends past a change of stratum: for each triangle of each vertex and each of its
    slacks, the point of that facet of the vertex's DStretch nearest ``end`` (L1, the
    vertex's ear towards its parent held), where the triangle is flat and both of its
    signs give one configuration, with the triangle's sign flipped, when the exact leg from
    it to ``end`` keeps the assignment."""
    out = []
    for k, vertex in enumerate(system.pattern.vertices):
        slack, offset = vertex.fold.stretch.slack_system
        rows = vertex.fold.stretch.slack_rows
        for row in range(slack.shape[0]):
            if _turns_a_side(vertex.fold, row // rows):
                continue
            x = _on_facet(system, forest, end, k, slack[row], offset[row])
            if x is None or not _keeps(system, forest, x, end, signs):
                continue
            flipped = [s.copy() for s in signs]
            flipped[k][row // rows] *= -1
            at = system.state(x, signs, hinges)
            if np.abs(system.state(x, flipped, hinges).fold_angles - at.fold_angles).max() \
                    > FLIPPED:                       # not flat enough to change strata
                continue
            tail = exact_leg(system, forest, at, end, signs, hinges, resolution)
            if tail is not None:
                out.append(_End(x, tuple(flipped), tuple(tail)))
    return out


def _turns_a_side(fold: SingleVertexFold, t: int) -> bool:
    """Whether triangle ``t`` of ``fold``'s tree is an ear of an M or V crease: flat, it
    holds that crease at 0 or +-pi, and the other sign takes it to the other side."""
    sides = [int(s) for s in fold.tree.triangle_edges[t] if s < fold.n]
    if len(sides) != 2:
        return False
    crease = ({sides[0], (sides[0] + 1) % fold.n} & {sides[1], (sides[1] + 1) % fold.n}).pop()
    return fold.assignment[crease] in 'MV'


def _retracted(system: CoupledPattern, forest: ExactForest, end: _End,
               hinges: Dict[int, float], resolution: float) -> List[_End]:
    """Ends on the straight leg from ``end`` towards flat, at ``RETRACTED`` shares of the
    part of it (in ``RETRACTION`` steps) that keeps the assignment, each followed by the
    leg back to ``end`` and its tail."""
    flat = forest.flat
    points = forest.segment(end.x, flat, np.linspace(0.0, 1.0, RETRACTION + 1))
    kept_to = 0
    while kept_to < RETRACTION and _keeps(system, forest, end.x, points[kept_to + 1],
                                          end.signs):
        kept_to += 1
    if not kept_to:
        return []
    out = []
    for share in RETRACTED * kept_to / RETRACTION:
        x = forest.segment(end.x, flat, np.array([share]))[0]
        tail = exact_leg(system, forest, system.state(x, end.signs, hinges), end.x,
                         end.signs, hinges, resolution)
        if tail is not None:
            out.append(_End(x, end.signs, tuple(tail) + end.tail[1:]))
    return out


def _on_facet(system: CoupledPattern, forest: ExactForest, end: np.ndarray, k: int,
              slack: scipy.sparse.csr_matrix, offset: float) -> Optional[np.ndarray]:
    """``end`` (stacked diagonals, D) with vertex ``k`` moved to the nearest point (L1) of
    its polytope where ``offset + slack @ x == 0``, its ear towards its parent held, and
    its subtree following (:meth:`ExactForest.nearest`); None where there is none."""
    lo, hi = system.offsets[k], system.offsets[k + 1]
    a, b, cols = forest.held(k)
    rows = scipy.sparse.vstack([scipy.sparse.csr_matrix(a), slack, -slack], format='csr')
    moved = nearest_l1(rows, np.concatenate([b, [-offset, offset]]), end[lo:hi], cols,
                       end[lo:hi][cols])
    if moved is None:
        return None
    x = end.copy()
    x[lo:hi] = moved
    return forest.nearest(x)


def _ways(system: CoupledPattern, forest: ExactForest, wanted: List[Tuple[np.ndarray, ...]],
          goal: Dict[int, float], resolution: float, physical: bool,
          rng: np.random.Generator
          ) -> Iterator[Tuple[List[PatternState], Dict[int, float]]]:
    """Checked paths from flat whose states are the points ``P`` tried, and the goal each
    drives: the rays in the strata ``wanted`` first (no equation solved along them), then
    the paths driving one crease (in steps of ``STEP``, or of the resolution where that is
    coarser; :func:`~fold_planner.patterns.path_refinement.resolved` refines the part
    taken)."""
    creases = system.pattern.creases
    lead = creases[np.argsort(-np.abs([goal[int(e)] for e in creases]))][:LEADS]
    for e in lead:
        ray = _ray(system, forest, wanted, {int(e): FIRST * np.sign(goal[int(e)])}, rng)
        leg = None if ray is None else exact_leg(system, forest, system.flat, *ray, {},
                                                 resolution)
        path = None if leg is None else _checked(system, leg, physical)
        if path is not None:
            yield path, {}
    for e in lead:
        led = {int(e): goal[int(e)]}
        try:
            yield fold_from_flat(system, led, max(resolution, STEP), rng, physical), led
        except PlanningError:
            continue


def _ray(system: CoupledPattern, forest: ExactForest, wanted: List[Tuple[np.ndarray, ...]],
         driven: Dict[int, float], rng: np.random.Generator
         ) -> Optional[Tuple[np.ndarray, List[np.ndarray]]]:
    """The far end (stacked diagonals) and the strata of the straight leg from flat through
    an exact configuration next to a cone direction with the ``driven`` crease's angle,
    when those strata are among ``wanted``, as far as ``REACH`` and the assignment allow;
    None without one."""
    pattern = system.pattern
    u = cone_of(pattern).direction(driven, rng)
    if u is None:
        return None
    rho, closure = polished(solver_of(pattern), driven, u)
    if closure > CLOSED:
        return None
    x, signs = vertex_start(system, rho, closure, rng)
    x = forest.nearest(x)
    flat = forest.flat
    if x is None or not any(_same(signs, s) for s in wanted) \
            or not _keeps(system, forest, flat, x, signs):
        return None
    far = None
    for scale in REACH:
        budget.check()
        point = forest.nearest(flat + scale * (x - flat))     # into the polytopes
        if point is None or not _keeps(system, forest, flat, point, signs):
            break
        far = point
    return None if far is None else (far, signs)


def _keeps(system: CoupledPattern, forest: ExactForest, start: np.ndarray, end: np.ndarray,
           signs: Sequence[np.ndarray]) -> bool:
    """Whether the exact leg from stacked diagonals ``start`` to ``end`` keeps every M and
    V crease on its side at ``SAMPLES`` points (denser next to ``start``)."""
    share = np.linspace(0.0, 1.0, SAMPLES) ** 2
    rho = np.array([s.fold_angles for s in system.states(
        forest.segment(start, end, share), signs, [{}] * SAMPLES)])
    letters = system.pattern.doc.edges_assignment
    return not (np.any(rho[:, letters == 'M'] > SIDE) or np.any(rho[:, letters == 'V'] < -SIDE))


def _same(signs: Sequence[np.ndarray], other: Sequence[np.ndarray]) -> bool:
    """Whether two per-vertex sign vectors are the same strata."""
    return all(np.array_equal(a, b) for a, b in zip(signs, other))


def _checked(system: CoupledPattern, states: List[PatternState], physical: bool
             ) -> Optional[List[PatternState]]:
    """``states`` when they make a path by every rule, faces kept apart with ``physical``
    (:func:`~fold_planner.patterns.pattern_path.chained`, ``kept``), else None."""
    chain, why = chained(system, states)
    if why:
        return None
    chain, hit = kept(system, chain, physical)
    return None if hit else chain
