"""Fold paths: straight, Manhattan and across strata, turned into crease-angle trajectories.

A plan goes from a start deformation to a goal (a deformation, ``'flat'``, or
target fold angles) in four steps:

1. The goal is resolved to shape parameters and signs (:mod:`fold_planner.targets`).
2. Triangles whose signs differ are flipped at computed singular deformations
   (:mod:`fold_planner.strata`), which splits the path into legs, each inside
   the closure of one stratum.
3. Each leg is straight (``linear``), or a sequence of single-diagonal moves
   (``manhattan``, :mod:`fold_planner.manhattan`); ``auto`` takes Manhattan
   moves where an order exists and a straight leg elsewhere.  Every leg lies in
   DStretch because DStretch is convex.
4. The path is time-parametrised under per-crease limits (:mod:`fold_planner.timing`).

The path is computed in a chart (:mod:`fold_planner.charts`): the construction tree of
the fold, or another triangulation of the same vertex where that one is super-singular
at the start or the goal.  Ends that are super-singular in every chart (the flat state of
90-90-90-90, fully folded states) are reached as limits of a straight leg, and the
triangles singular there may take either sign inside the leg: the planner tries these
sign choices in turn.  Every candidate is checked on its own trajectory
(:mod:`fold_planner.path_checks`): it must end exactly at the goal, be continuous, keep
the assignment, never pass +-pi and never penetrate; the first valid one is returned.

Moving one diagonal changes the shapes of its two triangles only, so only the
fold angles at their (at most four) vertices change: ``Segment.moving_creases``.
"""

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np

from fold_planner import charts, manhattan, strata, timing
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.goals import Goal, goal_state, state_of
from fold_planner.path_checks import path_violation, state_violation
from fold_planner.tolerances import REGULAR
from fold_planner.vertex_fold import Deformations, SingleVertexFold

#: Path types.
METHODS = ('auto', 'linear', 'manhattan')
#: Default per-crease limits: rad/s and rad/s^2.
DEFAULT_MAX_VELOCITY = 1.0
DEFAULT_MAX_ACCELERATION = 2.0
__all__ = ['default_joint_names', 'Goal', 'METHODS', 'Plan', 'plan', 'Segment']


@dataclass(frozen=True)
class Segment:
    """One straight piece of a path.

    Attributes
    ----------
    kind : str
        ``'manhattan'`` (one diagonal moves) or ``'linear'``.
    signs : ndarray of int8, shape (n - 2,)
        Stratum signs along the segment, +1 / -1.
    moving_diagonals, moving_creases : tuple of int
        Diagonals that change, and creases whose fold angles change.
    """

    kind: str
    signs: np.ndarray
    moving_diagonals: Tuple[int, ...]
    moving_creases: Tuple[int, ...]


@dataclass(frozen=True)
class Plan:
    """A planned fold motion.

    Attributes
    ----------
    fold : SingleVertexFold
        The chart: the fold that was planned for, over the tree the waypoints use (its own,
        or another triangulation of the same vertex where that one is super-singular).
    waypoints : ndarray, shape (K, n - 3)
        Shape parameters of the start, every corner, and the goal, rad.
    waypoint_signs : ndarray of int8, shape (K, n - 2)
        Their signs, 0 at singular triangles.
    segments : tuple of Segment, length K - 1
    trajectory : Trajectory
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
        """The waypoints as a batch of states (K,), the two ends exact."""
        batch = Deformations(self.fold, self.waypoints, self.waypoint_signs)
        with np.errstate(invalid='ignore', divide='ignore'):     # super-singular ends
            points, rho = batch.crease_directions.copy(), batch.fold_angles.copy()
        for row, end in ((0, self.start), (-1, self.goal)):
            points[row], rho[row] = end.crease_directions, end.fold_angles
        return Deformations(self.fold, self.waypoints, self.waypoint_signs, points, rho)

    def state_at(self, t: float) -> Deformations:
        """The state at time ``t`` (s, clamped): exact at the ends, placed in between.

        Fold angles are those of the placement, on the side of +-pi the trajectory is on.
        """
        traj = self.trajectory
        if t <= 0.0 or len(traj.time_from_start) == 1:
            return self.start
        if t >= traj.duration:
            return self.goal
        beta, signs = traj.state_at(t)
        state = Deformations(self.fold, beta, signs)
        j = int(np.argmin(np.abs(traj.time_from_start - t)))
        if np.any(state.super_singular):              # next to a super-singular end
            return Deformations(self.fold, traj.diagonals[j], traj.signs[j],
                                traj.crease_directions[j], traj.positions[j])
        rho = state.fold_angles
        rho = rho + 2 * np.pi * np.round((traj.positions[j] - rho) / (2 * np.pi))
        return Deformations(self.fold, beta, signs, state.crease_directions, rho)


def default_joint_names(n: int, prefix: str = 'crease_') -> Tuple[str, ...]:
    """Joint names of ``n`` creases: ``<prefix>0 .. <prefix>{n-1}``."""
    return tuple(f'{prefix}{i}' for i in range(n))


def _quads(fold: SingleVertexFold) -> List[Tuple[int, ...]]:
    """Per diagonal, the vertices of its two triangles: the creases it moves."""
    tri = fold.tree.triangles
    return [tuple(sorted(set(tri[a].tolist()) | set(tri[b].tolist())))
            for a, b in fold.tree.diagonal_triangles]


def _chart(fold: SingleVertexFold, start: Deformations, goal: Deformations):
    """The chart of a plan: regular at both ends if one is, else regular inside."""
    ends = [start.crease_directions, goal.crease_directions]
    chart, margin = charts.chart_for(fold, ends)
    if margin >= REGULAR:
        return chart
    chart, margin = charts.chart_for(fold, ends, weight=charts.inside_margins(*ends))
    if margin < REGULAR:
        raise NoPathError('no path: in every construction tree some diagonal is at 0 or pi at '
                          'both the start and the goal, so no chart describes the motion '
                          'between them')
    return chart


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
        Per-crease limits, rad/s and rad/s^2.
    resolution : float
        Largest fold-angle change between trajectory points, rad.
    joint_names : sequence of n str, optional
        Default ``crease_0 .. crease_{n-1}``.
    rng : numpy.random.Generator or int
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
        Bad input, naming the field (also a start or goal that breaks the assignment or,
        when ``physical``, penetrates).
    NoPathError
        No valid path joins start and goal (different components of DSpace, no Manhattan
        order, or every candidate breaks the assignment or collides); the message says why.
    GoalUnreachableError
        Target fold angles out of reach.
    """
    if method not in METHODS:
        raise FoldInputError(f"method: {method!r} is not one of {', '.join(METHODS)}")
    vmax = timing.limits(max_velocity, fold.n, 'max_velocity')
    amax = timing.limits(max_acceleration, fold.n, 'max_acceleration')
    names = tuple(joint_names) if joint_names is not None else default_joint_names(fold.n)
    if len(names) != fold.n:
        raise FoldInputError(f'joint_names: need {fold.n} names, got {len(names)}')
    timing.check_resolution(resolution)
    start_state = state_of(fold, start, 'start')
    goal_state_, residual = goal_state(fold, goal, start_state, rng)
    fixed = (start_state.signs != 0) & (goal_state_.signs != 0)
    strata.check_connected(fold.stretch, np.where(fixed, start_state.signs, 1),
                           np.where(fixed, goal_state_.signs, 1))
    for name, state in (('start', start_state), ('goal', goal_state_)):
        why = state_violation(fold, state.fold_angles, state.crease_directions, physical)
        if why is not None:
            raise FoldInputError(f'{name}: {why}')
    chart = _chart(fold, start_state, goal_state_)
    a = chart.configuration(start_state.crease_directions, start_state.fold_angles)
    b = chart.configuration(goal_state_.crease_directions, goal_state_.fold_angles)
    if np.array_equal(a.fold_angles, b.fold_angles) \
            and np.allclose(a.crease_directions, b.crease_directions, atol=1e-12, rtol=0):
        trajectory = timing.at_rest(a, np.where(a.signs == 0, 1, a.signs), names)
        return Plan(chart, a.diagonals[None], a.signs[None], (), trajectory, residual, a, b)
    attempt = _Attempt(chart, a, b, vmax, amax, names, resolution, physical)
    return attempt.run(method, residual)


class _Attempt:
    """Candidate paths between two exact states of one chart, tried until one is valid.

    A candidate is a choice of signs for the triangles singular at the ends
    (:func:`strata.sign_choices`) and a path type; ``auto`` also tries straight legs when
    its Manhattan moves break the assignment or collide.
    """

    def __init__(self, chart: SingleVertexFold, start: Deformations, goal: Deformations,
                 vmax: np.ndarray, amax: np.ndarray, names: Tuple[str, ...],
                 resolution: float, physical: bool) -> None:
        self.chart, self.start, self.goal = chart, start, goal
        self.vmax, self.amax, self.names = vmax, amax, names
        self.resolution, self.physical = resolution, physical

    def run(self, method: str, residual: Optional[float]) -> Plan:
        """The first valid candidate, or NoPathError with the reasons the others failed."""
        variants = ('auto', 'linear') if method == 'auto' else (method,)
        reasons: List[str] = []
        for first, last in strata.sign_choices(self.start.signs, self.goal.signs):
            for variant in variants:
                try:
                    result = self._candidate(first, last, variant, residual)
                except NoPathError as err:
                    reasons.append(str(err))
                    continue
                why = path_violation(self.chart, result.trajectory, self.goal,
                                     self.resolution, self.physical)
                if why is None:
                    return result
                reasons.append(f'no valid path: {why}')
        distinct = list(dict.fromkeys(reasons))
        more = f' ({len(reasons)} candidate paths tried' + (
            f"; others: {'; '.join(distinct[1:3])})" if len(distinct) > 1 else ')')
        raise NoPathError(distinct[0] + (more if len(reasons) > 1 else ''))

    def _candidate(self, first: np.ndarray, last: np.ndarray, method: str,
                   residual: Optional[float]) -> Plan:
        chart, a, b = self.chart, self.start, self.goal
        legs, here, signs = [], a.diagonals, first
        for corner, flipped in strata.crossings(chart.stretch, a.diagonals, b.diagonals,
                                                first, last):
            legs.append((here, corner, signs))
            here, signs = corner, np.where(flipped, last, signs).astype(np.int8)
        legs.append((here, b.diagonals, signs))
        points, segments = _segments(chart, legs, method, (np.any(a.super_singular),
                                                           np.any(b.super_singular)))
        if not segments:
            raise NoPathError('no path: start and goal have the same shape parameters in '
                              f'tree {chart.tree.spec} but are different states')
        waypoints = np.array(points)
        segment_signs = np.array([s.signs for s in segments])
        stratum = np.concatenate([segment_signs[:1], segment_signs])
        waypoint_signs = np.where(chart.stretch.singular(waypoints), 0, stratum).astype(np.int8)
        trajectory = timing.parametrise(chart, waypoints, segment_signs, self.vmax, self.amax,
                                        self.names, self.resolution, ends=(a, b))
        return Plan(chart, waypoints, waypoint_signs, tuple(segments), trajectory, residual,
                    a, b)


def _segments(fold: SingleVertexFold, legs, method: str, super_singular: Tuple[bool, bool]):
    """Waypoints and segments of the legs, each straight or split into Manhattan moves.

    A leg from or to a super-singular end stays straight: a Manhattan move would hold the
    diagonal at 0 or pi while others move, where the chart does not determine the state.
    """
    quads = _quads(fold)
    points, segments = [legs[0][0]], []
    for k, (a, b, signs) in enumerate(legs):
        if np.max(np.abs(b - a), initial=0.0) <= manhattan.SAME:
            continue
        kind, corners = 'linear', [b]
        straight = (k == 0 and super_singular[0]) or (k == len(legs) - 1 and super_singular[1])
        if method != 'linear' and not straight:
            try:
                corners, kind = manhattan.moves(fold.stretch, a, b), 'manhattan'
            except NoPathError:
                if method == 'manhattan':
                    raise
        for corner in corners:
            moved = np.flatnonzero(np.abs(corner - points[-1]) > manhattan.SAME)
            if moved.size == 0:
                continue
            creases = sorted(set().union(*(quads[j] for j in moved)))
            segments.append(Segment(kind, signs, tuple(moved.tolist()), tuple(creases)))
            points.append(corner)
    return points, segments
