"""Timed fold motions of crease patterns with many vertices, and their FOLD animations.

On a pattern whose shared creases are all exact couplings, a goal that gives every crease
(the file's target) is reached by the exact path from flat, straight in every vertex's
DStretch with no equation solved (:meth:`~fold_planner.patterns.exact_forest.ExactForest.
segment`); where that path breaks a rule (as a degree-8 vertex's straight path can, next
to flat), the target is tried as the others are, then, where it has M or V creases, by the
exact detour that keeps them (:func:`~fold_planner.patterns.exact_detour.detour`), and
that error reported if all fail.
Otherwise the path is :func:`~fold_planner.patterns.pattern_path.fold_from_flat` with steps
small enough that no crease turns by more than ``resolution`` between two points (tried once
``COARSE`` times coarser on the driven creases, then again scaled by the largest turn seen);
a full target there is driven by its leading creases alone
(:func:`~fold_planner.patterns.target_leaders.leaders`) and its arrival measured.  A motion
from a folded state goes straight to the goal where that path keeps every rule
(:func:`~fold_planner.patterns.pattern_path.fold_between`); else, and for the goal flat, it
first goes back to flat the way that state was reached (the reversed path of ``back``,
checked again in 3D), at rest at flat.
Its crease angles are timed rest to rest under per-crease velocity and acceleration limits
by the planner's own profile (:mod:`~fold_planner.patterns.motion_timing`).
"""

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.pattern_kinematics import panel_poses, panel_tree, vertex_coords
from fold_planner.errors import (FoldInputError, GoalUnreachableError, NoPathError,
                                 PlanningError, StoppedPathError)
from fold_planner.patterns.exact_detour import detour, exact_leg
from fold_planner.patterns.exact_forest import ExactForest, exact_forest
from fold_planner.patterns.flat_lock import flat_lock
from fold_planner.patterns.joint_start import vertex_start
from fold_planner.patterns.motion_timing import MIN_POINTS, timed
from fold_planner.patterns.path_refinement import PASSES, resolved
from fold_planner.patterns.pattern_path import (chained, check_goal, checked, fold_between,
                                                fold_from_flat, kept)
from fold_planner.patterns.target_leaders import full_target, leaders
from fold_planner.patterns.vertex_pattern import animation_document
from fold_planner.planning import timing
from fold_planner.simplex.kinematics import wrap
from fold_planner.tolerances import IK_TOLERANCE

#: Largest turn of any crease between two frames of an animation, rad.
FRAME_STEP = 0.05
#: The first path is planned this many times coarser than ``resolution``; the largest turn
#: of any crease along it then sets the step of the final one.
COARSE = 4.0
#: Longest path from flat (states) that a motion from a folded state straight to its goal
#: extends (its ``origin``); beyond it the motion goes back through flat, which starts the
#: path anew, so that a node's memory of how it got where it is stays bounded.
HISTORY = 5000
#: rad: the largest miss of a full target at which a path driven by its leading creases
#: arrives (else it ended on another configuration with those angles).
ARRIVAL = 1e-4
#: An exact configuration of an all-exact pattern: its forest, stacked diagonals, signs.
_Exact = Tuple[ExactForest, np.ndarray, List[np.ndarray]]


@dataclass(frozen=True, eq=False)
class PatternMotion:
    """A timed path of a pattern: from flat, from a folded state back through flat, or
    from a folded state straight to the goal.

    Attributes
    ----------
    states : list of PatternState
    times : ndarray, shape (N,)
        s from the start, strictly increasing.
    positions, velocities, accelerations : ndarray, shape (N, C)
        Fold angles of ``pattern.creases`` (rad), rad/s, rad/s^2.
    coords : ndarray, shape (N, V, 3)
        Every vertex, m, the base panel (of face 0) held fixed.
    target_error : float
        rad, the largest miss of a goal crease at the end, measured.
    time_optimal_bound : float
        s, a lower bound on any motion along this path within the limits (per rest-to-rest
        piece, the bang-bang time of the crease that moves furthest).
    origin : tuple of PatternState
        The path from flat to the first state of a motion from a folded state straight to
        the goal (its last is ``states[0]``); empty when the motion starts at flat or goes
        back through it.
    """

    states: List[PatternState]
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    coords: np.ndarray
    target_error: float
    time_optimal_bound: float
    origin: Tuple[PatternState, ...] = ()

    @property
    def coupling_residual(self) -> float:
        """rad, the largest disagreement of a shared crease's two ends along the motion."""
        return max(s.coupling_residual for s in self.states)

    @property
    def duration(self) -> float:
        """s."""
        return float(self.times[-1])

    @property
    def path_from_flat(self) -> Tuple[PatternState, ...]:
        """The path from flat to the last state (``back`` of the next motion): ``origin``
        and the states after the first, or the states from the last at flat on."""
        if self.origin:
            return self.origin + tuple(self.states[1:])
        at = max((k for k, s in enumerate(self.states) if not np.any(s.fold_angles)), default=0)
        return tuple(self.states[at:])


def _exact_target(system: CoupledPattern, goal: Dict[int, float]) -> Optional[_Exact]:
    """On an all-exact pattern with a full target (:func:`~fold_planner.patterns.
    target_leaders.full_target`, e.g. rounded): its forest, and the stacked diagonals and
    signs of an exact configuration near it (:meth:`ExactForest.nearest`); None where it
    does not apply."""
    forest = exact_forest(system)
    target = None if forest is None else full_target(system, goal)
    if target is None:
        return None
    x, signs = vertex_start(system, *target, np.random.default_rng(0))
    x = forest.nearest(x)
    return None if x is None else (forest, x, signs)


def _exact_path(system: CoupledPattern, exact: Optional[_Exact], goal: Dict[int, float],
                resolution: float, physical: bool) -> Optional[List[PatternState]]:
    """The exact path from flat to ``exact`` (:func:`_exact_target` of ``goal``;
    :func:`~fold_planner.patterns.exact_detour.exact_leg`, no equation solved) with points
    no crease turns by more than ``resolution`` between; None where it does not apply.

    Raises
    ------
    StoppedPathError
        The path breaks a rule of a path (where and why, and the part before)."""
    states = None if exact is None else exact_leg(
        system, exact[0], system.flat, *exact[1:],
        {int(e): goal[int(e)] for e in system.hinges()}, resolution)
    if states is None:
        return None
    states, why = chained(system, states)
    states, hit = kept(system, states, physical)
    if why or hit:
        raise StoppedPathError(f'goal: the exact path from flat: {hit or why}', states)
    return states


def _path(system: CoupledPattern, goal: Dict[int, float], resolution: float, rng,
          physical: bool):
    """A checked path whose creases turn by at most ``resolution`` per step (faces kept
    apart when ``physical``): the exact one of an all-exact pattern's full target when it
    serves, else by continuation, a full target's driven by its leading creases
    (:func:`~fold_planner.patterns.target_leaders.leaders`) and its arrival measured; an
    exact path that breaks a rule is tried so too (first steps in charts only), then by an
    exact detour (:func:`_instead`), and its error stands where all fail (with why the
    others failed too)."""
    exact = _exact_target(system, goal)
    try:
        states = _exact_path(system, exact, goal, resolution, physical)
    except StoppedPathError as err:
        return _instead(system, goal, exact, resolution, rng, physical, err)
    if states is not None:
        return states
    lead = leaders(system, goal)
    if lead is None:
        return _continuation(system, goal, resolution, rng, physical)
    return _led(system, goal, lead, resolution, rng, physical, False)


def _instead(system: CoupledPattern, goal: Dict[int, float], exact: _Exact, resolution: float,
             rng, physical: bool, err: StoppedPathError) -> List[PatternState]:
    """The path to an all-exact pattern's full ``goal`` (``exact``: :func:`_exact_target`)
    whose exact path from flat stopped (``err``, raised where no other way serves): driven
    by its leading creases, else, where it has M or V creases, by an exact detour that
    keeps them on their sides."""
    why, lead = '', leaders(system, goal)
    if lead is not None:
        try:
            return _led(system, goal, lead, resolution, rng, physical, True)
        except (PlanningError, FoldInputError) as led:
            why = f' (driven by its leading creases instead: {led})'
    letters = system.pattern.doc.edges_assignment[system.pattern.creases]
    signed = np.isin(letters, ('M', 'V')).any()
    states = detour(system, *exact, goal, resolution, physical,
                    np.random.default_rng(rng)) if signed else None
    if states is None:
        tried = '; no exact detour found' if signed else ''
        raise StoppedPathError(f'{err}{why}{tried}', err.path) from None
    return states


def _led(system: CoupledPattern, goal: Dict[int, float], lead, resolution: float, rng,
         physical: bool, charted: bool) -> List[PatternState]:
    """The path to the full ``goal`` by continuation driven by its leading creases
    (``lead``: :func:`~fold_planner.patterns.target_leaders.leaders`), its arrival checked
    (:func:`_arrived`); ``charted`` as :func:`~fold_planner.patterns.pattern_path.
    fold_from_flat` has it."""
    states = _continuation(system, lead[0], resolution, rng, physical, charted)
    _arrived(goal, *lead, states)
    return states


def _arrived(goal: Dict[int, float], run: Dict[int, float], closure: float,
             states: List[PatternState]) -> None:
    """Raise StoppedPathError when the path driven by the full ``goal``'s leading creases
    ``run`` ends off the goal (by more than ``ARRIVAL`` rad, or ten times the goal's
    ``closure``, at some crease: another configuration with those creases' angles)."""
    miss, e = _miss(states[-1], goal)
    if miss > max(ARRIVAL, 10 * closure):
        raise StoppedPathError(
            f'goal: the path driven by edges {sorted(k for k in run if run[k])} '
            f'to their target angles ends on another configuration: edge {e} at '
            f'{np.degrees(states[-1].fold_angles[e]):+.3f} deg against the target\'s '
            f'{np.degrees(goal[e]):+.3f}', states)


def _continuation(system: CoupledPattern, goal: Dict[int, float], resolution: float, rng,
                  physical: bool, charted: bool = False) -> List[PatternState]:
    """:func:`_path` by continuation from flat, refined to ``resolution`` (``charted`` as
    :func:`~fold_planner.patterns.pattern_path.fold_from_flat` has it)."""
    largest = max((abs(a) for a in goal.values()), default=0.0)
    fine = min(resolution, largest / (MIN_POINTS - 1)) if largest else resolution
    step = min(COARSE * resolution, largest / (MIN_POINTS - 1)) if largest else resolution
    try:
        states = fold_from_flat(system, goal, step, rng, physical, charted=charted)
    except PlanningError:                            # perhaps too coarse: at the fine step
        states = fold_from_flat(system, goal, fine, rng, physical, charted=charted)
    states = resolved(states, goal, resolution, lambda s, step: fold_from_flat(
        system, goal, largest / (len(s) - 1) * step, rng, physical, s, charted=charted))
    if states is None:
        raise PlanningError(f'resolution: no path found whose creases turn by at most '
                            f'{resolution:.3g} rad per point in {PASSES} passes')
    states, why = kept(system, states, physical)
    if why:
        raise StoppedPathError(f'goal: {why}', states)
    return states


def plan_motion(pattern: CreasePattern, goal: Dict[int, float], max_velocity=1.0,
                max_acceleration=2.0, resolution: float = timing.RESOLUTION,
                rng=0, back: Sequence[PatternState] = (), physical: bool = True,
                tolerance: float = IK_TOLERANCE) -> PatternMotion:
    """Fold ``pattern`` to ``goal`` (FOLD edge -> rad) in time: from flat, or from the last
    state of ``back`` (a path from flat, e.g. a former motion's ``path_from_flat``) straight
    to the goal where that path keeps every rule, else back to flat first.  With
    ``physical`` no two faces penetrate (the assignment and +-pi hold either way);
    ``tolerance`` (rad) as in :class:`CoupledPattern`.

    Raises
    ------
    FoldInputError
        Bad limits or resolution, a goal edge that is no crease, or a goal against a
        crease's assignment.
    GoalUnreachableError
        No way to start folding: the goal folds a crease that is proved to stay flat
        (:func:`~fold_planner.patterns.flat_lock.flat_lock`), or no first step is found.
    NoPathError
        The way back to flat penetrates.
    StoppedPathError
        A path that stops: where and why, and the furthest configuration reached with its
        measured miss of the goal; ``path`` is the valid part of the path from flat,
        ``motion`` that part timed (after the way back) where it could be refined to
        ``resolution``, else None.
    """
    creases = pattern.creases
    vmax = timing.limits(max_velocity, len(creases), 'max_velocity')
    amax = timing.limits(max_acceleration, len(creases), 'max_acceleration')
    resolution = min(timing.check_resolution(resolution), FRAME_STEP)
    system = CoupledPattern(pattern, tolerance)
    wanted = check_goal(system, goal)            # the miss is measured from ``goal`` itself
    why = flat_lock(pattern, tolerance, whole=False).blocking(wanted)
    if why:
        raise GoalUnreachableError(f'goal: {why}')
    limits = (vmax, amax, resolution)
    direct = _direct(back[-1], wanted, resolution, rng, physical) \
        if 1 < len(back) <= HISTORY and wanted else None
    if direct is not None:
        return _motion(pattern, [direct], goal, limits, tuple(back))
    why = checked(system, list(back)[::-1], physical, 'the way back to flat') \
        if len(back) > 1 else ''
    if why:                      # planned as a linkage: the way back is not physical
        raise NoPathError(f'goal: {why}')
    pieces = [list(back)[::-1]] if len(back) > 1 else []
    try:
        forward = _path(system, wanted, resolution, rng, physical)
    except StoppedPathError as err:
        raise _stopped(system, err, goal, pieces, limits, physical) from None
    except GoalUnreachableError:                 # no first step: perhaps a proof of why
        why = flat_lock(pattern, tolerance).blocking(wanted)
        if why:
            raise GoalUnreachableError(f'goal: {why}') from None
        raise
    return _motion(pattern, pieces + [forward] if len(forward) > 1 or not pieces else pieces,
                   goal, limits)


def _direct(start: PatternState, goal: Dict[int, float], resolution: float, rng,
            physical: bool) -> Optional[List[PatternState]]:
    """A checked path from the folded ``start`` straight to ``goal``
    (:func:`~fold_planner.patterns.pattern_path.fold_between`, steps of the resolution,
    refined or planned again with smaller steps where another crease turns more, as
    :func:`_path` does), or None where it stops (the caller goes through flat)."""
    change = max(abs(a - start.fold_angles[e]) for e, a in goal.items())
    try:
        states = resolved(fold_between(start, goal, resolution, rng, physical), goal,
                          resolution, lambda s, step: fold_between(
                              start, goal, change / (len(s) - 1) * step, rng, physical))
    except PlanningError:
        return None
    return None if states is None or kept(start.system, states, physical)[1] else states


def _motion(pattern: CreasePattern, pieces: List[List[PatternState]], goal: Dict[int, float],
            limits, origin: Tuple[PatternState, ...] = ()) -> PatternMotion:
    """The timed motion along consecutive paths (``limits``: the velocity and acceleration
    limits (C,) and the resolution, as :func:`~fold_planner.patterns.motion_timing.
    timed`), its miss of ``goal`` measured; ``origin`` as :class:`PatternMotion` has it."""
    states, times, q, vel, acc, bound = timed(pieces, pattern.creases, *limits)
    coords = vertex_coords(pattern, *panel_poses(pattern, np.array([s.fold_angles
                                                                    for s in states]),
                                                 panel_tree(pattern)))
    return PatternMotion(states, times, q, vel, acc, coords, _miss(states[-1], goal)[0], bound,
                         origin)


def _miss(state: PatternState, goal: Dict[int, float]) -> Tuple[float, int]:
    """rad, the largest miss of a goal crease at ``state``, and that crease (-1 for none)."""
    misses = {e: abs(float(wrap(state.fold_angles[e] - a))) for e, a in goal.items()}
    worst = max(misses, key=misses.get, default=-1)
    return misses.get(worst, 0.0), worst


def _stopped(system: CoupledPattern, err: StoppedPathError, goal: Dict[int, float],
             pieces: List[List[PatternState]], limits, physical: bool) -> StoppedPathError:
    """``err`` of a path to ``goal`` after ``pieces`` (the way back to flat), with the
    furthest configuration reached: its measured miss in the message, and the valid part
    of the path timed as ``motion`` where its creases turn by at most the resolution per
    point (refined as in :func:`_path`, the points inserted checked again; else None)."""
    if len(err.path) < 2:
        return err
    path = resolved(err.path, goal, limits[2])
    motion = _motion(system.pattern, pieces + [path], goal, limits) \
        if path is not None and not kept(system, path, physical)[1] else None
    miss, e = _miss(err.path[-1], goal)
    steps = len(err.path) - 1
    return StoppedPathError(
        f'{err}; the furthest configuration reached ({steps} step{"s" * (steps > 1)} from flat) '
        f'misses the goal by {np.degrees(miss):.3g} deg (edge {e} at '
        f'{np.degrees(err.path[-1].fold_angles[e]):.3g} deg)', err.path, motion)


def motion_animation(pattern: CreasePattern, motion: PatternMotion) -> Dict[str, Any]:
    """A FOLD 1.2 animation (:func:`~fold_planner.patterns.vertex_pattern.animation_document`):
    one frame per point, ``edges_foldAngle`` in degrees (0 for edges that do not fold),
    ``frame_fold_planner:time`` in s."""
    degrees = np.zeros((len(motion.states), len(pattern.doc.edges_vertices)))
    degrees[:, pattern.creases] = np.degrees([s.fold_angles[pattern.creases]
                                              for s in motion.states])
    return animation_document(pattern.doc, motion.coords, degrees,
                              [{'frame_fold_planner:time': float(t)} for t in motion.times])
