"""Finer passes of a fold path: points inserted between a path's states where a crease
turns by more than the resolution, so that the path keeps its way instead of being planned
again (a pattern with free modes could meet another path).

Between two states in one chart and stratum the points lie on the straight line of their
diagonals (DStretch is convex), moved back onto the equations with the goal's creases in
proportion; from flat the diagonals go with the square of the share (fold angles grow as
its root).  Where that chord leaves the strata (near flat, a vertex with free modes swings
through faces of its DStretch), the points are bounded steps from the straight line of the
fold angles (:func:`~fold_planner.patterns.bounded_step.bounded_step`).  Every point must
keep every rule of a path (:func:`~fold_planner.patterns.pattern_path.broken`).
"""

import itertools
from typing import Dict, List, Optional

import numpy as np

from fold_planner.patterns.coupled import PatternState
from fold_planner.patterns.pattern_charts import carried
from fold_planner.patterns.pattern_path import (bounded_after, broken, continuous, JUMP,
                                                split, STEP)
from fold_planner.patterns.pattern_solve import kept_solve
from fold_planner.simplex.kinematics import wrap
from fold_planner.tolerances import TOLERANCE

#: Passes that shrink the step of a path until no crease turns by more than the resolution,
#: and the margin they aim below it (the largest turn is not quite proportional to the step).
PASSES, MARGIN = 4, 0.97


def refined(states: List[PatternState], goal: Dict[int, float], most: float,
            jump: float = JUMP * STEP) -> Optional[List[PatternState]]:
    """The path ``states`` (from flat, or from a folded start) to ``goal`` (FOLD edge ->
    rad) with points inserted where a crease turns by more than ``most`` rad between two:
    evenly along the straight line between the two diagonals (DStretch is convex), each
    point moved back onto the equations by the coupled solve with the goal's creases in
    proportion and the creases flat at both ends held flat (one left a hair past 0 too,
    :func:`~fold_planner.patterns.pattern_solve.kept_solve`), so the path keeps its way.
    Where the two are in charts or strata that do not hold both (a chart changed between
    them), or that chord does not serve, the points are bounded steps from the straight
    line of the fold angles.  None when neither serves: a point that does not converge, or
    one that breaks a rule of the path."""
    out = states[:1]
    free = set(states[0].system.hinges().tolist())           # the same in every chart
    for last, state in zip(states, states[1:]):
        creases = state.system.pattern.creases
        turn = float(np.abs(wrap(state.fold_angles[creases] - last.fold_angles[creases]))
                     .max(initial=0.0))
        count = int(np.ceil(turn / most))
        if count > 1:
            start = state.system.flat if last is states[0] and not np.any(
                last.fold_angles) else _in_charts(last, state)       # from flat, or on
            shares = np.arange(1, count) / count
            inner = _between(start, state, shares, goal, free, out[-1], jump) \
                if start is not None and _within(start.signs, state.signs) else None
            inner = inner or _bounded_between(last, state, shares, goal, free, out[-1], jump)
            if inner is None:
                return None
            out += inner
        out.append(state)
    return out


def _within(signs, strata) -> bool:
    """Whether every vertex's ``signs`` are its ``strata`` but where they are 0."""
    a, b = (np.concatenate(s) if len(s) else np.zeros(0) for s in (signs, strata))
    return bool(np.all((a == b) | (a == 0)))


def _share_of(a: PatternState, b: PatternState, share: float,
              goal: Dict[int, float]) -> Dict[int, float]:
    """The goal's creases ``share`` of the way from ``a``'s fold angles to ``b``'s."""
    return {e: (1 - share) * a.fold_angles[e] + share * b.fold_angles[e] for e in goal}


def _in_charts(a: PatternState, b: PatternState) -> Optional[PatternState]:
    """``a`` in the charts of ``b`` (a singular triangle signed as in ``b``), or None when
    they do not place it (:func:`~fold_planner.patterns.pattern_charts.carried`)."""
    return a if a.system is b.system else carried(a, b.system, np.random.default_rng(0),
                                                  like=b.signs)


def _between(a: PatternState, b: PatternState, shares: np.ndarray, goal: Dict[int, float],
             free: set, last: PatternState, jump: float) -> Optional[List[PatternState]]:
    """The points ``shares`` of the way from ``a`` to ``b`` (one chart, ``b``'s strata)
    after ``last`` (``free``: the hinges), or None (see :func:`refined`).

    From flat the diagonals go with the square of the share (fold angles grow as the root
    of a diagonal's change there).  A point that does not converge with the creases flat at
    both ends held is tried again with those flat at ``b`` held too: a crease that reaches
    0 between ``a`` and ``b`` stays there (on a face of DStretch, by its assignment)."""
    system = b.system
    flat_b = np.abs(b.fold_angles) <= TOLERANCE
    holds = [np.flatnonzero(flat_b & (np.abs(a.fold_angles) <= TOLERANCE)),
             np.flatnonzero(flat_b)]
    holds = [{e: 0.0 for e in held.tolist() if e in system.seen} for held in holds]
    out: List[PatternState] = []
    for share in shares:
        angles = _share_of(a, b, share, goal)
        along = share ** 2 if a is system.flat else share
        state = None
        chord = a.stacked + along * (b.stacked - a.stacked)
        starts = [chord] + ([last.stacked] if last.system is system else [])
        for held, start in itertools.product(
                holds[:1] if len(holds[0]) == len(holds[1]) else holds, starts):
            driven, hinges = split(angles, free)
            x, r = kept_solve(system, start, b.signs, {**held, **driven})
            if np.max(np.abs(r), initial=0.0) <= system.floor:       # as exact as its ends
                state = continuous(system, system.quick_state(x, b.signs, hinges), last)
                break
        if state is None or broken(system, state, last, jump):
            return None
        out.append(state)
        last = state
    return out


def _bounded_between(a: PatternState, b: PatternState, shares: np.ndarray,
                     goal: Dict[int, float], free: set, last: PatternState,
                     jump: float) -> Optional[List[PatternState]]:
    """:func:`_between` by bounded steps (:func:`~fold_planner.patterns.pattern_path.
    bounded_after`), each from the fold angles on the straight line between ``a``'s and
    ``b``'s, in whatever charts and strata have room there: for an interval whose
    diagonals' chord leaves the strata (near flat, a vertex with free modes swings through
    faces of its DStretch that its ends are both off)."""
    creases = b.system.pattern.creases
    turn = wrap(b.fold_angles[creases] - a.fold_angles[creases])
    rng = np.random.default_rng(0)
    out: List[PatternState] = []
    for share in shares:
        angles = _share_of(a, b, share, goal)
        driven, hinges = split(angles, free)
        state = bounded_after(last.system, driven, last, None, hinges, rng, jump,
                              a.fold_angles[creases] + share * turn)
        if state is None:
            return None
        out.append(state)
        last = state
    return out


def resolved(states: List[PatternState], goal: Dict[int, float], resolution: float,
             again=None) -> Optional[List[PatternState]]:
    """``states`` with points inserted (:func:`refined`), or planned again by
    ``again(states, shrink)`` (the path at ``shrink`` times the goal creases' step ``states``
    took) where that does not serve, until no crease turns by more than ``resolution``
    between two points, in ``PASSES`` passes; None when they do not get there."""
    creases = states[0].system.pattern.creases
    for _ in range(PASSES):
        turn = largest_turn(states, creases)
        if turn <= resolution:
            return states
        finer = refined(states, goal, MARGIN * resolution)    # the same path, more points
        if finer is None and again is None:
            return None
        states = finer or again(states, MARGIN * resolution / turn)
    return states if largest_turn(states, creases) <= resolution else None


def largest_turn(states: List[PatternState], creases: np.ndarray) -> float:
    """rad, the largest turn of a crease between two consecutive states."""
    rho = np.array([s.fold_angles[creases] for s in states])
    return float(np.abs(wrap(np.diff(rho, axis=0))).max(initial=0.0))
