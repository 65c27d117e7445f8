"""Fold paths of a crease pattern from flat to fold-angle goals, by continuation.

The driven creases go from 0 to their goals in equal steps of at most ``step`` rad; the
first step is solved from scratch (:func:`~fold_planner.patterns.pattern_solve.solve_pattern`,
which picks each vertex's stratum by its assignment), every later one from the previous
state in the same strata (:meth:`CoupledPattern.solve`); a step that leaves the
assignment there is solved again in fold angles with the assignment as bounds
(:mod:`~fold_planner.patterns.bounded_step`), and where a vertex's tree nears degenerate the
path goes on in another chart (:mod:`~fold_planner.patterns.pattern_charts`).  Every state
of the path is checked, independently of how it was found: the equations hold (to the system's
tolerance), the shared creases agree, the assignment is kept, no crease passes +-pi, no
crease turns by more than ``JUMP`` steps between two states (a jump would be another
branch), the panels placed in 3D from every state's fold angles close (:func:`checked`,
from the fold angles alone), and, for a physical path, no two faces penetrate.
"""

import dataclasses
from typing import Dict, List, Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.disjoint_sets import DisjointSets
from fold_planner.errors import FoldInputError, StoppedPathError
from fold_planner.patterns.bounded_step import bounded_step
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.face_collision import first_penetrating
from fold_planner.patterns.pattern_charts import recharted
from fold_planner.patterns.pattern_kinematics import (closure_residual, panel_poses,
                                                      panel_tree, vertex_coords)
from fold_planner.patterns.pattern_solve import off_assignment, solve_pattern
from fold_planner.simplex.kinematics import wrap
from fold_planner.tolerances import ANGLE_TOLERANCE_DEG, TOLERANCE

#: Largest step of a driven crease between two states, rad.
STEP = 0.05
#: A crease that turns by more than this many steps between two states has jumped.
JUMP = 10.0
#: Branches from flat a path tries (its first step from other starts) before it says where
#: it stops.
TRIES = 4
#: Largest disagreement of the panels placed from a state's fold angles across the creases
#: the panel tree does not cross, relative to the pattern's size (or m, below 1 m).
CLOSED = 1e-8


def flat_state(system: CoupledPattern) -> PatternState:
    """The flat pattern as a state: every vertex at its exact flat deformation (one object
    per system: do not modify it)."""
    return system.flat


def continuous(system: CoupledPattern, state: PatternState,
               last: PatternState) -> PatternState:
    """``state`` with a crease fully folded (within ``TOLERANCE`` of +-pi, which ``wrap``
    reads as +pi) given the sign it came from: a mountain at -pi stays -pi."""
    rho = state.fold_angles.copy()
    e = system.pattern.creases
    flip = (np.abs(rho[e]) > np.pi - TOLERANCE) & (rho[e] * last.fold_angles[e] < 0)
    if not flip.any():
        return state
    rho[e[flip]] -= 2 * np.pi * np.sign(rho[e[flip]])
    return dataclasses.replace(state, fold_angles=rho)


def broken(system: CoupledPattern, state: PatternState, last: PatternState,
           limit: float) -> str:
    """Why ``state`` may not follow ``last`` on a path, or ''."""
    pattern = system.pattern
    rho = state.fold_angles[pattern.creases]
    if state.coupling_residual > system.tolerance:
        return f'shared creases disagree by {state.coupling_residual:.3g} rad'
    off = off_assignment(pattern, state)
    if off:
        return off
    before = last.fold_angles[pattern.creases]
    turn = np.abs(wrap(rho - before))
    if turn.max(initial=0.0) > limit:
        e = int(pattern.creases[np.argmax(turn)])
        return f'edge {e} turns by {turn.max():.3g} rad in one step (another branch)'
    passed = np.abs(rho - before) > np.pi                  # a small turn across +-pi
    if passed.any():
        return f'edge {int(pattern.creases[np.argmax(passed)])} passes +-180 deg'
    return ''


def chained(system: CoupledPattern, states: List[PatternState], jump: float = JUMP * STEP
            ) -> Tuple[List[PatternState], str]:
    """The states of a path from flat (first) that follow one another by the rules of the
    module docstring (a crease at +-pi keeps its side), up to the first that breaks one,
    and why ('' for none)."""
    out = states[:1]
    for k, state in enumerate(states[1:], 1):
        state = continuous(system, state, out[-1])
        why = broken(system, state, out[-1], jump)
        if why:
            return out, f'the path stops at {k / (len(states) - 1):.0%} of the way: {why}'
        out.append(state)
    return out, ''


def checked(system: CoupledPattern, states: List[PatternState], physical: bool = True,
            what: str = 'the path') -> str:
    """Check the path of ``states`` (called ``what``) in 3D: the panels placed from each
    state's fold angles must close (``CLOSED``, or ten times the system's tolerance, of
    the pattern's size; else a bug, raised as RuntimeError), and with ``physical`` no two
    faces may penetrate.  Where it first penetrates, or ''."""
    return kept(system, states, physical, what)[1]


def kept(system: CoupledPattern, states: List[PatternState], physical: bool = True,
         what: str = 'the path') -> Tuple[List[PatternState], str]:
    """:func:`checked`, and the states before the first that penetrates (all of them when
    none does)."""
    hit = _penetration(system, states, physical, what)
    return (states, '') if hit is None else \
        (states[:hit[0]], _penetrates(what, hit, len(states)))


def _penetrates(what: str, hit: Optional[Tuple[int, Tuple[int, int]]], count: int) -> str:
    """The message of a penetration ``hit`` (state, faces) on a path of ``count`` states
    called ``what``, or '' for None."""
    if hit is None:
        return ''
    k, (f, g) = hit
    return f'{what} stops at {k / max(count - 1, 1):.0%} of the way: faces {f} and {g} penetrate'


def _penetration(system: CoupledPattern, states: List[PatternState], physical: bool,
                 what: str) -> Optional[Tuple[int, Tuple[int, int]]]:
    """:func:`checked`'s checks: the first state whose faces penetrate and the two faces,
    or None."""
    pattern = system.pattern
    tree = panel_tree(pattern)
    rho = np.array([s.fold_angles for s in states])
    rot, shift = panel_poses(pattern, rho, tree)
    miss = closure_residual(pattern, rho, tree, rot, shift)
    size = float(np.linalg.norm(np.ptp(pattern.doc.flat_coords, axis=0)))
    open_ = np.flatnonzero(~(miss <= max(CLOSED, 10 * system.tolerance) * max(size, 1.0)))
    if open_.size:
        raise RuntimeError(f'{what}: state {open_[0]} does not close: its panels miss by '
                           f'{miss[open_[0]]:.3g} m')
    return first_penetrating(pattern, vertex_coords(pattern, rot, shift)) if physical else None


def _predicted(solved: List[np.ndarray]) -> np.ndarray:
    """The next point of a path in equal steps, extrapolated from its last (up to three)
    points: quadratic, linear, or the last point."""
    if len(solved) >= 3:
        return 3 * solved[-1] - 3 * solved[-2] + solved[-3]
    return 2 * solved[-1] - solved[-2] if len(solved) == 2 else solved[-1]


def _first(system: CoupledPattern, driven: Dict[int, float], rng,
           like: Optional[List[PatternState]], charted: bool) -> PatternState:
    """The first step: by Gauss-Newton from the first folded state of ``like`` in its
    charts and strata when that converges (diagonals move with the square of the fold near
    flat), else :func:`solve_pattern` afresh (``charted`` as there)."""
    if like is not None and len(like) > 1:
        charts = like[1].system
        x0, x1 = charts.flat.stacked, like[1].stacked
        known = {e: like[1].fold_angles[e] for e in driven}
        share = min(1.0, max((a / known[e] for e, a in driven.items() if known[e]),
                             default=1.0))
        x, r = charts.newton(x1, like[1].signs, driven, x0 + share ** 2 * (x1 - x0))
        if r is not None:
            return charts.state(x, like[1].signs)
    return solve_pattern(system, driven, rng, charted=charted)


def check_goal(system: CoupledPattern, goal: Dict[int, float]) -> Dict[int, float]:
    """``goal`` (FOLD edge -> rad) as ints and floats; an angle within
    ``ANGLE_TOLERANCE_DEG`` past 0 on the wrong side of its assignment (a FOLD writer's
    rounding) is 0.

    Raises
    ------
    FoldInputError
        An edge that is no crease, an angle that is not finite, or one on the wrong side of
        its assignment.
    """
    goal = {int(e): float(a) for e, a in goal.items()}
    free = set(system.hinges().tolist())
    letters = system.pattern.doc.edges_assignment
    for e, angle in goal.items():
        if e not in free and e not in system.seen:
            raise FoldInputError(f'goal: edge {e} is no crease of the pattern')
        if not np.isfinite(angle):
            raise FoldInputError(f'goal: edge {e} at {angle!r} rad is not a finite angle')
        side = {'M': -1.0, 'V': 1.0}.get(str(letters[e]), 0.0)
        if side * angle < -np.radians(ANGLE_TOLERANCE_DEG):
            rule = 'mountain crease must stay <= 0' if side < 0 else \
                'valley crease must stay >= 0'
            raise FoldInputError(f'goal: edge {e} ({letters[e]}) at {np.degrees(angle):+.6g} '
                                 f'deg breaks its assignment: a {rule}')
        if side * angle < 0:
            goal[e] = 0.0
    return goal


def fold_from_flat(system: CoupledPattern, goal: Dict[int, float], step: float = STEP,
                   rng=0, physical: bool = True, like: Optional[List[PatternState]] = None,
                   tries: int = TRIES, charted: bool = False) -> List[PatternState]:
    """States from flat (first) to ``goal`` (FOLD edge -> rad, driven creases; last).

    Driven hinges (creases with no interior vertex) are set, the rest solved; with
    ``physical`` no two faces may penetrate at any state
    (:mod:`~fold_planner.patterns.face_collision`).  ``like``: another path to this goal
    (e.g. a coarser one), whose strata this one keeps when it can.  A path that stops or
    penetrates is tried again on other branches from flat (its first step from other
    starts, only those in charts when ``charted``: :func:`solve_pattern`), ``tries`` in
    all.

    Raises
    ------
    FoldInputError
        A goal edge that is no crease, or a goal against a crease's assignment.
    GoalUnreachableError
        The first step has no configuration (the pattern cannot start folding that way).
    StoppedPathError
        No try reached the goal: where (share of the way) and why the one that went
        furthest stopped, and its valid part (``path``).
    """
    goal = check_goal(system, goal)
    free = set(system.hinges().tolist())
    if not any(goal.values()):                           # flat meets it: no motion
        return [flat_state(system)]
    goal = {**idle(system, goal), **goal}
    steps = max(1, int(np.ceil(max(abs(a) for a in goal.values()) / step)))
    driven = {e: a / steps for e, a in goal.items() if e not in free}
    rng = np.random.default_rng(rng)
    furthest: List[PatternState] = []
    for attempt in range(max(1, tries)):
        first = _first(system, driven, rng, like if attempt == 0 else None, charted)
        states, why = _continued(first, [flat_state(system)], goal, steps, JUMP * step, rng)
        valid, hit = kept(system, states, physical)
        if not (hit or why):
            return states
        if len(valid) > len(furthest):
            furthest, stop = valid, hit or why              # a penetration before any stop
    raise StoppedPathError(f'goal: {stop}' + (f' (best of {tries} branches from flat)'
                                              if tries > 1 else ''), furthest)


def fold_between(start: PatternState, goal: Dict[int, float], step: float = STEP, rng=0,
                 physical: bool = True) -> List[PatternState]:
    """States from ``start`` (first; a folded state, in its charts and strata) straight to
    ``goal`` (FOLD edge -> rad; last): the goal's creases move in equal steps of at most
    ``step`` rad from their angles at ``start``, the rest solved as in
    :func:`fold_from_flat` (a group of vertices with no goal crease stays where it is).
    One branch is tried; the caller may go through flat instead.

    Raises
    ------
    FoldInputError
        As :func:`fold_from_flat`.
    StoppedPathError
        Where and why it stops, and its valid part (``path``).
    """
    system = start.system
    goal = check_goal(system, goal)
    base = start.fold_angles
    goal = {**idle(system, goal, base), **goal}
    largest = max(abs(a - base[e]) for e, a in goal.items())
    if largest <= TOLERANCE:                             # there already: no motion
        return [start]
    steps = max(1, int(np.ceil(largest / step)))
    states, why = _continued(None, [start], goal, steps, JUMP * step, rng)
    valid, hit = kept(system, states, physical)
    if hit or why:
        raise StoppedPathError(f'goal: from the folded start, {hit or why}', valid)
    return states


def idle(system: CoupledPattern, goal: Dict[int, float],
         base: Optional[np.ndarray] = None) -> Dict[int, float]:
    """Every crease of a group of interior vertices (joined by shared creases) that has no
    crease in ``goal``, and every free hinge not in it, held where it is (FOLD edge -> its
    angle in ``base``, rad by FOLD edge; flat when None): a group the goal does not drive
    stays put instead of taking whatever small fold the first step's start gives it."""
    pattern = system.pattern
    groups = DisjointSets(len(pattern.vertices))
    for u, v in pattern.shared_ends.tolist():
        groups.union(u, v)
    moved = {groups.find(k) for e in goal for k, _ in system.seen.get(e, ())}
    held = [e for k, vertex in enumerate(pattern.vertices) if groups.find(k) not in moved
            for e in vertex.edges.tolist()]
    held += [int(e) for e in system.hinges() if int(e) not in goal]
    return {e: 0.0 if base is None else float(base[e]) for e in held}


def _continued(first: Optional[PatternState], states: List[PatternState], goal: Dict,
               steps: int, jump: float, rng) -> Tuple[List[PatternState], str]:
    """The path on from ``states`` (its start) in ``steps`` equal steps of the driven
    creases from their angles at ``states[0]``, the first solved already (``first``; None
    to solve it from the start too), and why it stopped ('' when it reached the goal).

    Each step is solved from the last in its strata; a step that has no configuration there
    or breaks a rule is solved again in fold angles with the assignment as bounds
    (:func:`_bounded`).  Where a vertex's tree comes near degenerate (a diagonal near 0 or
    pi, a triangle near flat), the path goes on in a chart with more room there
    (:func:`~fold_planner.patterns.pattern_charts.recharted`)."""
    last = first or states[-1]
    system, solved, signs = last.system, [last.stacked], last.signs
    free = set(system.hinges().tolist())
    rng = np.random.default_rng(rng)
    base = states[0].fold_angles
    for k in range(1, steps + 1):
        budget.check()
        share = k / steps
        at = {e: base[e] + (a - base[e]) * share for e, a in goal.items()}
        driven, hinges = split(at, free)
        x, r = solved[-1], np.zeros(0)
        if k > 1 or first is None:
            x, r = system.solve(x, signs, driven, _predicted(solved))
            solved = solved[-2:] + [x]
        miss = float(np.max(np.abs(r), initial=0.0))
        state = continuous(system, system.quick_state(x, signs, hinges), states[-1]) \
            if miss <= system.tolerance else None
        why = broken(system, state, states[-1], jump) if state is not None else \
            f'no configuration in the same strata ({_worst(system, r, driven)})'
        if why or miss > system.floor:            # or met only to the tolerance
            bounded = _bounded(system, driven, states, hinges, rng, jump)
            if bounded is None or (not why and bounded.coupling_residual >= miss):
                if why:
                    return states, (f'the path stops at {share:.0%} of the way: {why}, nor '
                                    'is it met with the assignment as bounds')
            else:
                state = bounded
                system, solved, signs = state.system, [state.stacked], state.signs
        states.append(state)
        moved = recharted(state, 2 * state.fold_angles - states[-2].fold_angles, rng) \
            if k < steps else state
        if moved is not state:
            system, solved, signs = moved.system, [moved.stacked], moved.signs
    return states, ''


def _bounded(system: CoupledPattern, driven: Dict[int, float], states: List[PatternState],
             hinges: Dict[int, float], rng, jump: float) -> Optional[PatternState]:
    """The step after ``states`` by :func:`bounded_after` (its first from a folded start
    predicted at that start)."""
    last = states[-1]
    before = states[-2] if len(states) > 1 else None
    ahead = None if before is not None or not np.any(last.fold_angles) else \
        last.fold_angles[system.pattern.creases]
    return bounded_after(system, driven, last, before, hinges, rng, jump, ahead)


def bounded_after(system: CoupledPattern, driven: Dict[int, float], last: PatternState,
                  before: Optional[PatternState], hinges: Dict[int, float], rng, jump: float,
                  ahead: Optional[np.ndarray] = None) -> Optional[PatternState]:
    """The state after ``last`` by :func:`~fold_planner.patterns.bounded_step.bounded_step`
    (its arguments), a crease at +-pi kept on its side, or None where it fails or breaks a
    rule of a path (``jump``: the largest turn of a crease, rad)."""
    state = bounded_step(system, driven, last, before, hinges, rng, ahead)
    state = None if state is None else continuous(system, state, last)
    return None if state is None or broken(state.system, state, last, jump) else state


def split(angles: Dict[int, float], free: set) -> Tuple[Dict[int, float], Dict[int, float]]:
    """FOLD edge -> rad ``angles`` as the creases at interior vertices (driven, solved for)
    and the ``free`` hinges (set)."""
    return ({e: v for e, v in angles.items() if e not in free},
            {e: v for e, v in angles.items() if e in free})


def _worst(system: CoupledPattern, r: np.ndarray, driven: Dict[int, float]) -> str:
    """The largest residual ``r`` of :meth:`CoupledPattern.solve` (rad) and its equation: a
    shared crease and the two interior vertices that disagree on it, or a driven crease."""
    k = int(np.argmax(np.abs(r)))
    shared = system.pattern.shared.tolist()
    if k >= len(shared):
        return f'residual {abs(r[k]):.3g} rad at driven edge {list(driven)[k - len(shared)]}'
    (u, _), (v, _) = system.seen[shared[k]]
    vertices = system.pattern.vertices
    return (f'residual {abs(r[k]):.3g} rad: vertices {vertices[u].vertex} and '
            f'{vertices[v].vertex} disagree on edge {shared[k]}')
