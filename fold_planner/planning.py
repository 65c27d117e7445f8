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

Moving one diagonal changes the shapes of its two triangles only, so only the
fold angles at their (at most four) vertices change: ``Segment.moving_creases``.
"""

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner import manhattan, strata, timing
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.targets import flat_deformation, FoldAngleGoal, solve_fold_angles
from fold_planner.vertex_fold import Deformations, SingleVertexFold

#: Path types.
METHODS = ('auto', 'linear', 'manhattan')
#: Default per-crease limits: rad/s and rad/s^2.
DEFAULT_MAX_VELOCITY = 1.0
DEFAULT_MAX_ACCELERATION = 2.0

Goal = Union[str, FoldAngleGoal, Deformations, Tuple[Sequence[float], Sequence[int]]]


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
    waypoints : ndarray, shape (K, n - 3)
        Shape parameters of the start, every corner, and the goal, rad.
    waypoint_signs : ndarray of int8, shape (K, n - 2)
        Their signs, 0 at singular triangles.
    segments : tuple of Segment, length K - 1
    trajectory : Trajectory
    ik_residual : float or None
        Largest fold-angle error of a fold-angle goal, rad.
    """

    fold: SingleVertexFold
    waypoints: np.ndarray
    waypoint_signs: np.ndarray
    segments: Tuple[Segment, ...]
    trajectory: timing.Trajectory
    ik_residual: Optional[float]

    @property
    def singular_triangles(self) -> List[List[int]]:
        """Singular triangles of every waypoint."""
        return [np.flatnonzero(s == 0).tolist() for s in self.waypoint_signs]


def default_joint_names(n: int, prefix: str = 'crease_') -> Tuple[str, ...]:
    """Joint names of ``n`` creases: ``<prefix>0 .. <prefix>{n-1}``."""
    return tuple(f'{prefix}{i}' for i in range(n))


def _deformation(fold: SingleVertexFold, value, name: str) -> Tuple[np.ndarray, np.ndarray]:
    """Shape parameters and signs (0 at singular) of a given deformation, validated."""
    try:
        if isinstance(value, Deformations):
            value = (value.diagonals, value.signs)
        diagonals, signs = value
        result = fold.forward(diagonals, signs)
    except FoldInputError as err:
        raise FoldInputError(f'{name}: {err}') from None
    except (TypeError, ValueError):
        raise FoldInputError(f'{name}: give (diagonals, signs) or a Deformations') from None
    if result.diagonals.ndim != 1:
        raise FoldInputError(f'{name}: give one deformation, got a batch of shape '
                             f'{result.diagonals.shape[:-1]}')
    return result.diagonals, result.signs


def _quads(fold: SingleVertexFold) -> List[Tuple[int, ...]]:
    """Per diagonal, the vertices of its two triangles: the creases it moves."""
    tri = fold.tree.triangles
    return [tuple(sorted(set(tri[a].tolist()) | set(tri[b].tolist())))
            for a, b in fold.tree.diagonal_triangles]


def plan(fold: SingleVertexFold, start, goal: Goal, method: str = 'auto',
         max_velocity=DEFAULT_MAX_VELOCITY, max_acceleration=DEFAULT_MAX_ACCELERATION,
         resolution: float = timing.RESOLUTION, joint_names: Optional[Sequence[str]] = None,
         rng=0) -> Plan:
    """Plan a fold motion and its crease-angle trajectory.

    Parameters
    ----------
    fold : SingleVertexFold
    start : Deformations or (diagonals, signs)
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

    Returns
    -------
    Plan

    Raises
    ------
    FoldInputError
        Bad input, naming the field.
    NoPathError
        Start and goal lie in different components of DSpace, or no Manhattan
        path exists (method ``manhattan``); the message says why.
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
    start_beta, start_signs = _deformation(fold, start, 'start')
    residual = None
    if isinstance(goal, str):
        if goal != 'flat':
            raise FoldInputError(f"goal: {goal!r} is not 'flat', fold angles or a deformation")
        goal_beta, goal_signs = flat_deformation(fold)
    elif isinstance(goal, FoldAngleGoal):
        own = np.where(start_signs == 0, 1, start_signs).astype(np.int8)
        goal_beta, goal_signs, residual = solve_fold_angles(fold, goal, start_beta, own, rng)
    else:
        goal_beta, goal_signs = _deformation(fold, goal, 'goal')
    first = np.where(start_signs != 0, start_signs, np.where(goal_signs != 0, goal_signs, 1))
    last = np.where(goal_signs != 0, goal_signs, first)
    legs, here, signs = [], start_beta, first.astype(np.int8)
    for corner, flipped in strata.crossings(fold.stretch, start_beta, goal_beta, first, last):
        legs.append((here, corner, signs))
        here, signs = corner, np.where(flipped, last, signs).astype(np.int8)
    legs.append((here, goal_beta, signs))
    points, segments = _segments(fold, start_beta, legs, method)
    waypoints = np.array(points)
    segment_signs = np.array([s.signs for s in segments]).reshape(-1, fold.n - 2)
    stratum = np.concatenate([segment_signs[:1], segment_signs]) if segments else first[None]
    waypoint_signs = np.where(fold.stretch.singular(waypoints), 0, stratum).astype(np.int8)
    if segments:
        trajectory = timing.parametrise(fold, waypoints, segment_signs, vmax, amax, names,
                                        resolution)
    else:
        trajectory = timing.at_rest(fold, start_beta, first, names)
    return Plan(fold, waypoints, waypoint_signs, tuple(segments), trajectory, residual)


def _segments(fold: SingleVertexFold, start: np.ndarray, legs, method: str):
    """Waypoints and segments of the legs, each straight or split into Manhattan moves."""
    quads = _quads(fold)
    points, segments = [start], []
    for a, b, signs in legs:
        if np.max(np.abs(b - a), initial=0.0) <= manhattan.SAME:
            continue
        kind, corners = 'linear', [b]
        if method != 'linear':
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
