"""Fold paths: straight, Manhattan and across strata, turned into crease-angle trajectories.

A plan goes from a start deformation to a goal (a deformation, ``'flat'``, or
target fold angles) in four steps:

1. The goal is resolved to shape parameters and signs (:mod:`fold_planner.planning.targets`).
2. Triangles whose signs differ are flipped at computed singular deformations
   (:mod:`fold_planner.planning.strata`), which splits the path into legs, each inside
   the closure of one stratum.
3. Each leg is straight (``linear``), or a sequence of single-diagonal moves
   (``manhattan``, :mod:`fold_planner.planning.manhattan`); ``auto`` takes Manhattan
   moves where an order exists and a straight leg elsewhere.  Every leg lies in
   DStretch because DStretch is convex.
4. The path is time-parametrised under per-crease limits (:mod:`fold_planner.planning.timing`).

The path is computed in charts (:mod:`fold_planner.simplex.charts`): the construction tree of the
fold, or another triangulation of the same vertex where that one is super-singular at the
start or the goal.  When no chart is regular at both ends but each end has one, the path
changes chart at a state regular in both (:mod:`fold_planner.planning.path_pieces`).  Ends that are
super-singular in every chart (the flat state of 90-90-90-90, some fully folded states)
are reached as limits of a straight leg.  The triangles singular at an end may take
either sign next to it: the planner tries these sign choices in turn.
Every candidate is checked on its own trajectory
(:mod:`fold_planner.planning.path_checks`): it must end exactly at the goal, be continuous, keep
the assignment, never pass +-pi and never penetrate; the first valid one is returned.

Moving one diagonal changes the shapes of its two triangles only, so only the
fold angles at their (at most four) vertices change: ``Segment.moving_creases``.
"""

from dataclasses import dataclass, replace
from itertools import chain, islice, product
from typing import Iterator, List, Optional, Sequence, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.planning import strata, timing
from fold_planner.planning.goals import Goal, goal_state, state_of
from fold_planner.planning.path_checks import path_violation, state_violation
from fold_planner.planning.path_pieces import build_piece, default_joint_names, METHODS, Piece, \
    Segment, Settings
from fold_planner.simplex import charts
from fold_planner.systems.physical_states import physical
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import REGULAR

#: Default per-crease limits: rad/s and rad/s^2.
DEFAULT_MAX_VELOCITY = 1.0
DEFAULT_MAX_ACCELERATION = 2.0
#: Most candidate paths fully built and checked before the planner gives up.
MAX_CANDIDATES = 96
#: Most candidate pieces attempted (each a few LPs and a coarse look, about 10 ms at n = 8).
MAX_ATTEMPTS = 256
#: Samples searched for states where a path may change chart or pass through.
CHANGE_SAMPLES = 512
#: Most intermediate states a path is tried through, and the largest fold that tries them.
VIA_STATES = 12
VIA_MAX_N = 50
__all__ = ['default_joint_names', 'Goal', 'METHODS', 'Plan', 'plan', 'Segment']


@dataclass(frozen=True)
class Plan:
    """A planned fold motion.

    Attributes
    ----------
    fold : SingleVertexFold
        The fold planned for.
    waypoints : ndarray, shape (K, n - 3)
        Shape parameters of the start, every corner, and the goal, rad, each in the chart of
        the segment it ends (the start: of the first segment).
    waypoint_signs : ndarray of int8, shape (K, n - 2)
        Their signs in that chart, 0 at singular triangles.
    segments : tuple of Segment, length K - 1
        Each with its chart (``Segment.chart``): the fold's own tree, or another where the
        fold's is super-singular.
    trajectory : Trajectory
        Its diagonals and signs are in the chart of each point's segment.
    ik_residual : float or None
        Largest fold-angle error of a fold-angle goal, rad.
    start, goal : Deformations
        The exact end states (crease directions and fold angles as given or solved).
    """

    fold: SingleVertexFold
    waypoints: np.ndarray
    waypoint_signs: np.ndarray
    segments: Tuple[Segment, ...]
    trajectory: timing.Trajectory
    ik_residual: Optional[float]
    start: Deformations
    goal: Deformations

    @property
    def singular_triangles(self) -> List[List[int]]:
        """Singular triangles of every waypoint."""
        return [np.flatnonzero(s == 0).tolist() for s in self.waypoint_signs]

    @property
    def waypoint_states(self) -> Deformations:
        """The waypoints as a batch of states of ``fold`` (K,), the two ends exact; fold
        angles in [-pi, pi] (the trajectory's, wrapped: +pi and -pi are kept apart)."""
        traj = self.trajectory
        rows = np.concatenate([[0], np.flatnonzero(np.diff(traj.segment)), [-1]]) \
            if self.segments else np.zeros(1, dtype=int)
        return self.fold.configuration(traj.crease_directions[rows],
                                       _wrapped(traj.positions[rows]))

    def state_at(self, t: float) -> Deformations:
        """The state at time ``t`` (s, clamped), of ``fold``: exact at the ends, placed by
        the segment's chart in between, on the side of +-pi the trajectory is on (fold
        angles wrapped to [-pi, pi])."""
        traj = self.trajectory
        if t <= 0.0 or len(traj.time_from_start) == 1:
            return self.start
        if t >= traj.duration:
            return self.goal
        times = traj.time_from_start
        j = int(np.clip(np.searchsorted(times, t, side='right'), 1, len(times) - 1))
        chart = self.segments[int(traj.segment[j])].chart
        before = traj.diagonals[j - 1]
        if self.segments[int(traj.segment[j - 1])].chart is not chart:     # chart change
            before = chart.inverse(traj.crease_directions[j - 1])[0]
        w = min(1.0, (t - times[j - 1]) / (times[j] - times[j - 1]))
        state = Deformations(chart, (1 - w) * before + w * traj.diagonals[j], traj.signs[j])
        k = j if w > 0.5 else j - 1
        if np.any(state.super_singular):                  # next to a super-singular end
            return self.fold.configuration(traj.crease_directions[k],
                                           _wrapped(traj.positions[k]))
        rho = state.fold_angles
        rho = rho + 2 * np.pi * np.round((traj.positions[k] - rho) / (2 * np.pi))
        return self.fold.configuration(state.crease_directions, _wrapped(rho))


def _wrapped(angles: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped to [-pi, pi], exactly +pi and -pi left as they are."""
    return angles - 2 * np.pi * np.round(angles / (2 * np.pi))


def plan(fold: SingleVertexFold, start, goal: Goal, method: str = 'auto',
         max_velocity=DEFAULT_MAX_VELOCITY, max_acceleration=DEFAULT_MAX_ACCELERATION,
         resolution: float = timing.RESOLUTION, joint_names: Optional[Sequence[str]] = None,
         rng=0, physical: bool = True) -> Plan:
    """Plan a fold motion and its crease-angle trajectory.

    Parameters
    ----------
    fold : SingleVertexFold
        With its assignment (``fold.assignment``), kept at every point.
    start : 'flat', Deformations or (diagonals, signs)
        One deformation: shape parameters (n - 3,), rad, and signs (n - 2,).
    goal : 'flat', FoldAngleGoal, Deformations or (diagonals, signs)
    method : {'auto', 'linear', 'manhattan'}
    max_velocity, max_acceleration : float or sequence of n floats
        Per-crease limits, rad/s in ``timing.VELOCITY_RANGE`` and rad/s^2 in
        ``timing.ACCELERATION_RANGE``.
    resolution : float
        Largest fold-angle change between trajectory points, rad, in
        ``timing.RESOLUTION_RANGE``; honoured exactly, with at most ``timing.point_cap(n)``
        points (else FoldInputError naming ``resolution``).
    joint_names : sequence of n distinct str, optional
        Default ``crease_0 .. crease_{n-1}``.
    rng : numpy.random.Generator or int >= 0
        Seeds the search of fold-angle goals; the default keeps plans repeatable.
    physical : bool
        Paper: no crease passes +-pi and no panels penetrate (default).  False plans the
        fold as a spherical linkage, as in the paper, where both are allowed.

    Returns
    -------
    Plan

    Raises
    ------
    FoldInputError
        Bad input, naming the field and its range (also a start or goal that breaks the
        assignment or, when ``physical``, penetrates); every field is checked before any
        work, even when the start is the goal.
    NoPathError
        No valid path joins start and goal (different components of DSpace, no Manhattan
        order, or every candidate breaks the assignment or collides); the message says why.
    GoalUnreachableError
        Target fold angles out of reach.
    """
    settings = Settings.checked(fold.n, method, max_velocity, max_acceleration, resolution,
                                joint_names, rng, physical)
    a, b, residual, free_side = _ends(fold, start, goal, rng, physical)
    settings = replace(settings, free_side=free_side)
    moved = np.abs(np.angle(np.exp(1j * (b.fold_angles - a.fold_angles)))).max()
    timing.check_points(np.ceil(moved / settings.resolution) + 1, fold.n,     # a lower bound
                        settings.resolution)
    if np.allclose(a.fold_angles, b.fold_angles, atol=1e-12, rtol=0) \
            and np.allclose(a.crease_directions, b.crease_directions, atol=1e-12, rtol=0):
        trajectory = timing.at_rest(a, np.where(a.signs == 0, 1, a.signs), settings.joint_names)
        return Plan(fold, a.diagonals[None], a.signs[None], (), trajectory, residual, a, b)
    return _search(fold, a, b, residual, method, settings)


def _search(fold: SingleVertexFold, a: Deformations, b: Deformations, residual, method: str,
            settings: Settings) -> Plan:
    """The first valid candidate path from ``a`` to ``b`` within the point cap; else the
    FoldInputError of the first candidate over the cap, else NoPathError.

    A candidate over the cap is passed over (at many creases a staircase of one move per
    diagonal needs far more points than a straight path).
    """
    reasons: List[str] = []
    too_long: List[FoldInputError] = []
    candidates = chain(_candidates(fold, a, b, method, settings, reasons),
                       _via(fold, a, b, method, settings, reasons))
    for pieces in islice(candidates, MAX_CANDIDATES):
        budget.check()
        result = _assemble(fold, pieces, residual, a, b)
        try:
            timing.check_points(len(result.trajectory.time_from_start), fold.n,
                                settings.resolution)
        except FoldInputError as err:
            too_long.append(err)
            continue
        why = path_violation(fold, result.trajectory, b, settings.resolution,
                             settings.physical, settings.free_side)
        if why is None:
            return result
        reasons.append(f'no valid path: {why}')
    if too_long:
        raise too_long[0]
    raise NoPathError(_summary(reasons))


def _ends(fold: SingleVertexFold, start, goal: Goal, rng, physical: bool):
    """The exact start and goal states, the IK residual and the goal's creases fully folded
    from either side (see ``goal_state``), checked: in one component of DSpace, and each
    keeping the assignment (and not penetrating when ``physical``)."""
    a = state_of(fold, start, 'start')
    b, residual, free_side = goal_state(fold, goal, a, rng, physical)
    fixed = (a.signs != 0) & (b.signs != 0)
    strata.check_connected(fold.stretch, np.where(fixed, a.signs, 1),
                           np.where(fixed, b.signs, 1))
    for name, state in (('start', a), ('goal', b)):
        why = state_violation(fold, state.fold_angles, state.crease_directions, physical)
        if why is not None:
            raise FoldInputError(f'{name}: {why}')
    return a, b, residual, free_side


def _summary(reasons: List[str]) -> str:
    """The first reason no candidate path was valid, and how many were tried."""
    if not reasons:
        return 'no path: no candidate path could be built'
    distinct = list(dict.fromkeys(reasons))
    if len(reasons) == 1:
        return distinct[0]
    others = f"; others: {'; '.join(distinct[1:3])}" if len(distinct) > 1 else ''
    return f'{distinct[0]} ({len(reasons)} candidate paths tried{others})'


def _assemble(fold: SingleVertexFold, pieces: Sequence[Piece], residual, a, b) -> Plan:
    waypoints = np.concatenate([pieces[0].waypoints[:1]] + [p.waypoints[1:] for p in pieces])
    signs = np.concatenate([pieces[0].waypoint_signs[:1]]
                           + [p.waypoint_signs[1:] for p in pieces])
    segments = tuple(s for p in pieces for s in p.segments)
    trajectory = timing.concatenate([p.trajectory for p in pieces])
    # the goal as reached: a crease it has at +-pi from either side keeps the arrival's side
    b = fold.configuration(b.crease_directions, _wrapped(trajectory.positions[-1]))
    return Plan(fold, waypoints, signs, segments, trajectory, residual, a, b)


def _variants(method: str) -> Tuple[str, ...]:
    """Path types to try: ``auto`` also tries straight legs."""
    return ('auto', 'linear') if method == 'auto' else (method,)


def _pieces(chart, a: Deformations, b: Deformations, method: str, settings: Settings,
            reasons: List[str]) -> Iterator[Piece]:
    """Pieces from ``a`` to ``b`` (states of ``chart``), one per sign choice and path type
    that can be built; the reasons of the others go to ``reasons``."""
    for (first, last), variant in product(strata.sign_choices(a.signs, b.signs),
                                          _variants(method)):
        if len(reasons) >= MAX_ATTEMPTS:
            return
        budget.check()
        try:
            yield build_piece(chart, a, b, first, last, variant, settings)
        except NoPathError as err:
            reasons.append(str(err))


def _candidates(fold: SingleVertexFold, a: Deformations, b: Deformations, method: str,
                settings: Settings, reasons: List[str]) -> Iterator[List[Piece]]:
    """Candidate paths as lists of pieces: in one chart regular at both ends if there is
    one; else through a change of chart if each end has a regular chart; else in the chart
    regular inside (super-singular ends reached as limits)."""
    ends = [a.crease_directions, b.crease_directions]
    chart, margin = charts.chart_for(fold, ends)
    if margin < REGULAR:
        chart_a, margin_a = charts.chart_for(fold, ends[:1])
        chart_b, margin_b = charts.chart_for(fold, ends[1:])
        if margin_a >= REGULAR and margin_b >= REGULAR:
            yield from _through_change(chart_a, chart_b, a, b, method, settings, reasons)
        chart, margin = charts.chart_for(fold, ends, weight=charts.inside_margins(*ends))
        if margin < REGULAR:
            reasons.append('no path: in every construction tree some diagonal is at 0 or pi '
                           'at both the start and the goal, so no chart describes a straight '
                           'motion between them')
            return
    in_chart = [chart.configuration(s.crease_directions, s.fold_angles) for s in (a, b)]
    for piece in _pieces(chart, *in_chart, method, settings, reasons):
        yield [piece]


def _via(fold: SingleVertexFold, a: Deformations, b: Deformations, method: str,
         settings: Settings, reasons: List[str]) -> Iterator[List[Piece]]:
    """Paths through an intermediate physical state: the first valid path from ``a`` to a
    sampled state, then the candidates from there to ``b`` (states halfway between ``a``
    and ``b`` in fold angles first, at most ``VIA_STATES``; folds of at most ``VIA_MAX_N``
    creases, as the penetration test of the samples costs O(n^2) each)."""
    if fold.n > VIA_MAX_N:
        return
    batch = fold.sample(CHANGE_SAMPLES, rng=1)
    keep = np.flatnonzero(physical(batch))
    halfway = 0.5 * (a.fold_angles + b.fold_angles)
    distance = np.max(np.abs(batch.fold_angles[keep] - halfway), axis=-1)
    for k in keep[np.argsort(distance, kind='stable')][:VIA_STATES]:
        if len(reasons) >= MAX_ATTEMPTS:
            return
        budget.check()
        middle = fold.configuration(batch.crease_directions[k], batch.fold_angles[k])
        first = next((p for p in _candidates(fold, a, middle, method, settings, reasons)
                      if _valid(fold, p, middle, settings)), None)
        if first is None:
            continue
        reached = fold.configuration(first[-1].trajectory.crease_directions[-1],
                                     first[-1].trajectory.positions[-1])
        for rest in _candidates(fold, reached, b, method, settings, reasons):
            yield first + rest


def _valid(fold: SingleVertexFold, pieces: List[Piece], goal: Deformations,
           settings: Settings) -> bool:
    """Whether the pieces make a valid path to ``goal`` (checked on their trajectory)."""
    trajectory = timing.concatenate([p.trajectory for p in pieces])
    return path_violation(fold, trajectory, goal, settings.resolution,
                          settings.physical) is None


def _through_change(chart_a, chart_b, a: Deformations, b: Deformations, method: str,
                    settings: Settings, reasons: List[str]) -> Iterator[List[Piece]]:
    """Paths that leave ``a`` straight in ``chart_a`` (regular at ``a``) and reach ``b`` in
    ``chart_b`` (regular at ``b``), changing chart at a state regular in both."""
    a_in = chart_a.configuration(a.crease_directions, a.fold_angles)
    goal = chart_b.configuration(b.crease_directions, b.fold_angles)
    for change in _changes(chart_a, chart_b, a_in, b):
        if len(reasons) >= MAX_ATTEMPTS:
            return
        budget.check()
        try:
            leg = build_piece(chart_a, a_in, change, change.signs, change.signs, 'linear',
                              settings)
        except NoPathError as err:
            reasons.append(str(err))
            continue
        reached = chart_b.configuration(leg.trajectory.crease_directions[-1],
                                        leg.trajectory.positions[-1])
        for rest in _pieces(chart_b, reached, goal, method, settings, reasons):
            yield [leg, rest]


def _changes(chart_a, chart_b, a: Deformations, b: Deformations) -> Iterator[Deformations]:
    """States of ``chart_a`` to change chart at, all regular in ``chart_b``: halfway from
    ``a`` towards ``b`` in each sign choice, then physical samples (assignment kept, no
    penetration), those halfway between ``a`` and ``b`` in fold angles first."""
    towards = chart_a.configuration(b.crease_directions, b.fold_angles)
    for first, _ in strata.sign_choices(a.signs, towards.signs):
        middle = Deformations(chart_a, 0.5 * (a.diagonals + towards.diagonals), first)
        if charts.tree_margin(chart_b.tree, middle.crease_directions) >= REGULAR:
            yield middle
    batch = chart_a.sample(CHANGE_SAMPLES, rng=0)
    keep = physical(batch) & (charts.tree_margin(chart_b.tree, batch.crease_directions)
                              >= REGULAR)
    halfway = 0.5 * (a.fold_angles + b.fold_angles)
    distance = np.max(np.abs(batch.fold_angles - halfway), axis=-1)
    for k in np.flatnonzero(keep)[np.argsort(distance[keep], kind='stable')]:
        yield batch[int(k)]
