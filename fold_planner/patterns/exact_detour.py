"""Exact paths of all-exact patterns: straight legs in DStretch, and the detour that reaches
a full target whose straight path from flat breaks its M/V assignment.

A leg (:func:`exact_leg`) is :meth:`~fold_planner.patterns.exact_forest.ExactForest.segment`
in one stratum, sampled so that no crease turns by more than the resolution between two
points: no equation is solved, closure and the shared creases hold by construction.

Next to flat, the configurations of a stratum that keep an M/V assignment are a thin horn
about the second-order cone's directions (:class:`~fold_planner.patterns.flat_cone.
FlatCone`): on a bird-base tree, 5e-5 of random DStretch points 10% of the way from flat
keep it, 6.7% at full length.  The straight leg from flat to such a target leaves the horn
at once; a straight leg to it from a point further out often stays in.  :func:`detour` tries
two legs, from flat to a point ``P`` then from ``P`` to the target, with ``P`` (in the
target's stratum) taken on

- the straight leg from flat through an exact configuration next to a cone direction (one
  target crease driven, polished, placed by :func:`~fold_planner.patterns.joint_start.
  vertex_start` and :meth:`ExactForest.nearest`), extended while it keeps the assignment;
- a path from flat driving one target crease alone
  (:func:`~fold_planner.patterns.pattern_path.fold_from_flat`), its first part then the way.

Cheap checks of the assignment at ``SAMPLES`` points of a leg pick ``P``; the path is then
checked as every path is (:func:`~fold_planner.patterns.pattern_path.chained`, ``kept``).
"""

from typing import Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from fold_planner.errors import PlanningError
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.exact_forest import ExactForest
from fold_planner.patterns.joint_start import cone_of, polished, solver_of, vertex_start
from fold_planner.patterns.path_refinement import MARGIN, PASSES, resolved
from fold_planner.patterns.pattern_path import STEP, chained, fold_from_flat, kept
from fold_planner.simplex.kinematics import wrap

#: Points per resolution step of a leg's first pass (fold angles grow as the root of the
#: share of the way from flat, so a leg from flat is sampled evenly in that root; the next
#: passes are spaced by the turn seen).
DENSE = 2
#: Target creases (the largest first) whose cone direction, and whose path driven alone,
#: give the points tried; the first angle of a cone direction (rad).
LEADS, FIRST = 6, 0.01
#: The straight leg from flat through a point next to a cone direction is extended up to
#: these multiples of its length; points checked for the assignment on a leg.
REACH, SAMPLES = np.geomspace(1.0, 1e4, 40), 200
#: Largest fold angle (rad) on the wrong side of an M or V crease at a cheap check.
SIDE = 1e-9


def exact_leg(system: CoupledPattern, forest: ExactForest, start: PatternState,
              end: np.ndarray, signs: Sequence[np.ndarray], hinges: Dict[int, float],
              resolution: float) -> Optional[List[PatternState]]:
    """States of the exact leg from ``start`` to stacked diagonals ``end`` (D,) in the
    strata ``signs`` (those of ``start`` unless it is flat), the hinges moving from their
    angles at ``start`` to ``hinges`` (FOLD edge -> rad), no crease turning by more than
    ``resolution`` (rad) between two; None when ``PASSES`` do not get there."""
    creases = system.pattern.creases
    power = 1.0 if np.any(start.fold_angles) else 2.0
    span = np.abs(wrap(system.state(end, signs).fold_angles - start.fold_angles)).max()
    root = np.linspace(0.0, 1.0, DENSE * (int(span / resolution) + 2))
    for _ in range(PASSES):
        share = root ** power
        states = system.states(forest.segment(start.stacked, end, share), signs, [
            {e: start.fold_angles[e] + f * (a - start.fold_angles[e]) for e, a in hinges.items()}
            for f in share])
        states[0] = start
        turn = np.abs(wrap(np.diff([s.fold_angles[creases] for s in states], axis=0)))
        if turn.max(initial=0.0) <= resolution:
            return states
        way = np.concatenate([[0.0], np.cumsum(turn.max(axis=1))])   # turned, rad
        root = np.interp(np.linspace(0.0, way[-1], int(np.ceil(
            way[-1] / (MARGIN * resolution))) + 1), way, root)
    return None


def detour(system: CoupledPattern, forest: ExactForest, end: np.ndarray,
           signs: Sequence[np.ndarray], goal: Dict[int, float], resolution: float,
           physical: bool, rng: np.random.Generator) -> Optional[List[PatternState]]:
    """A checked path from flat to the exact configuration ``end`` (stacked diagonals, D)
    with ``signs`` of the full target ``goal`` (FOLD edge -> rad) by two exact legs (see
    the module docstring), or None when no point tried serves."""
    hinges = {int(e): goal[int(e)] for e in system.hinges()}
    for before, led in _ways(system, forest, signs, goal, resolution, physical, rng):
        for k in range(len(before) - 1, 0, -1):
            if not (_same(before[k].signs, signs)
                    and _keeps(system, forest, before[k].stacked, end, signs)):
                continue
            prefix = resolved(before[:k + 1], led, resolution)
            leg = None if prefix is None else exact_leg(system, forest, prefix[-1], end, signs,
                                                        hinges, resolution)
            path = None if leg is None else _checked(system, prefix[:-1] + leg, physical)
            if path is not None:
                return path
            break
    return None


def _ways(system: CoupledPattern, forest: ExactForest, signs: Sequence[np.ndarray],
          goal: Dict[int, float], resolution: float, physical: bool,
          rng: np.random.Generator
          ) -> Iterator[Tuple[List[PatternState], Dict[int, float]]]:
    """Checked paths from flat whose states are the points ``P`` tried, and the goal each
    drives: the rays first (no equation solved along them), then the paths driving one
    crease (``STEP`` at most; :func:`~fold_planner.patterns.path_refinement.resolved`
    refines the part taken)."""
    creases = system.pattern.creases
    lead = creases[np.argsort(-np.abs([goal[int(e)] for e in creases]))][:LEADS]
    for e in lead:
        ray = _ray(system, forest, signs, {int(e): FIRST * np.sign(goal[int(e)])}, rng)
        leg = None if ray is None else exact_leg(system, forest, system.flat, ray, signs, {},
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


def _ray(system: CoupledPattern, forest: ExactForest, signs: Sequence[np.ndarray],
         driven: Dict[int, float], rng: np.random.Generator) -> Optional[np.ndarray]:
    """The far end (stacked diagonals) of the straight leg from flat through an exact
    configuration in the strata ``signs`` next to a cone direction with the ``driven``
    crease's angle, as far as ``REACH`` and the assignment allow; None without one."""
    pattern = system.pattern
    u = cone_of(pattern).direction(driven, rng)
    if u is None:
        return None
    rho, closure = polished(solver_of(pattern), driven, u)
    x, near = vertex_start(system, rho, closure, rng)
    x = forest.nearest(x)
    flat = forest.flat
    if x is None or not _same(near, signs) or not _keeps(system, forest, flat, x, signs):
        return None
    far = None
    for scale in REACH:
        point = forest.nearest(flat + scale * (x - flat))     # into the polytopes
        if point is None or not _keeps(system, forest, flat, point, signs):
            break
        far = point
    return far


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
