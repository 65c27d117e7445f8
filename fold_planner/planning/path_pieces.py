"""One chart's share of a fold path: legs through strata crossings, segments, trajectory.

A piece runs in one chart (construction tree) from an exact state to another.  Triangles
whose signs differ flip at computed singular deformations (:mod:`fold_planner.planning.strata`),
which splits the piece into legs; each leg is straight, or a sequence of single-diagonal
moves (:mod:`fold_planner.planning.manhattan`).  Before the piece is time-parametrised, a
cheap look at a coarse sampling rejects it when the chart's limit at a super-singular end is
another state, or when it breaks the assignment, passes +-pi or penetrates.
"""

from collections import Counter
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.patterns.collision import path_collision
from fold_planner.planning import manhattan, strata, timing
from fold_planner.planning.path_checks import arrival_miss
from fold_planner.systems.assignment import violations
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import LIMIT_TOLERANCE, TOLERANCE

#: Path types.
METHODS = ('auto', 'linear', 'manhattan')
#: How close to a super-singular end the chart's limit is probed, rad of the largest
#: diagonal change (at most half the leg); far above the 1e-12 rad at which placement
#: snaps a triangle to singular.
_PROBE = 1e-8


@dataclass(frozen=True)
class Segment:
    """One straight piece of a path.

    Attributes
    ----------
    kind : str
        ``'manhattan'`` (one diagonal moves) or ``'linear'``.
    signs : ndarray of int8, shape (n - 2,)
        Stratum signs along the segment, +1 / -1, of the chart's triangles.
    moving_diagonals, moving_creases : tuple of int
        Diagonals (of the chart) that change, and creases whose fold angles change.
    chart : SingleVertexFold
        The fold over the construction tree this segment is straight in.
    """

    kind: str
    signs: np.ndarray
    moving_diagonals: Tuple[int, ...]
    moving_creases: Tuple[int, ...]
    chart: SingleVertexFold


@dataclass(frozen=True)
class Settings:
    """What every piece of one plan shares: limits (n,), joint names, resolution, rules,
    and the creases the goal has fully folded from either side (bool (n,))."""

    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    joint_names: Tuple[str, ...]
    resolution: float
    physical: bool
    free_side: Optional[np.ndarray] = None

    @classmethod
    def checked(cls, n: int, method, max_velocity, max_acceleration, resolution, joint_names,
                rng, physical) -> 'Settings':
        """The settings of a plan request for ``n`` creases, every field of it checked
        (also ``method`` and ``rng``, which the settings do not keep).

        Raises
        ------
        FoldInputError
            Naming the first bad field and what it may be.
        """
        if not isinstance(method, str) or method not in METHODS:
            raise FoldInputError(f"method: {str(method)[:40]!r} is not one of "
                                 f"{', '.join(METHODS)}")
        if not isinstance(physical, (bool, np.bool_)):
            raise FoldInputError(f'physical: {str(physical)[:40]!r} is not True or False')
        try:
            np.random.default_rng(rng)
        except (TypeError, ValueError):
            raise FoldInputError(f'rng: {str(rng)[:40]!r} is neither a numpy Generator nor '
                                 'a seed (an int >= 0)') from None
        return cls(timing.limits(max_velocity, n, 'max_velocity'),
                   timing.limits(max_acceleration, n, 'max_acceleration'),
                   _joint_names(joint_names, n), timing.check_resolution(resolution),
                   bool(physical))


def default_joint_names(n: int, prefix: str = 'crease_') -> Tuple[str, ...]:
    """Joint names of ``n`` creases: ``<prefix>0 .. <prefix>{n-1}``."""
    return tuple(f'{prefix}{i}' for i in range(n))


def _joint_names(joint_names, n: int) -> Tuple[str, ...]:
    """``n`` distinct joint names (the default ones for None)."""
    if joint_names is None:
        return default_joint_names(n)
    names = tuple(joint_names) if isinstance(joint_names, (list, tuple, np.ndarray)) else ()
    if not all(isinstance(name, str) for name in names) or len(names) != n:
        raise FoldInputError(f'joint_names: need {n} names (strings), got '
                             f'{str(joint_names)[:60]!r}')
    twice = [name for name, count in Counter(names).items() if count > 1]
    if twice:
        raise FoldInputError(f'joint_names: {twice[0]!r} is given twice (names must be '
                             'distinct)')
    return names


@dataclass(frozen=True)
class Piece:
    """A path in one chart: waypoints (K, n - 3) and signs (K, n - 2), segments (K - 1)."""

    waypoints: np.ndarray
    waypoint_signs: np.ndarray
    segments: Tuple[Segment, ...]
    trajectory: timing.Trajectory


def build_piece(chart: SingleVertexFold, a: Deformations, b: Deformations, first: np.ndarray,
                last: np.ndarray, method: str, settings: Settings) -> Piece:
    """The piece from state ``a`` to ``b`` of the chart, leaving with signs ``first`` and
    arriving with ``last``.

    Raises
    ------
    NoPathError
        No crossing or Manhattan order, or the coarse look finds the piece invalid.
    """
    legs, here, signs = [], a.diagonals, first
    for corner, flipped in strata.crossings(chart.stretch, a.diagonals, b.diagonals,
                                            first, last):
        legs.append((here, corner, signs))
        here, signs = corner, np.where(flipped, last, signs).astype(np.int8)
    legs.append((here, b.diagonals, signs))
    points, segments = _segments(chart, legs, method, (bool(np.any(a.super_singular)),
                                                       bool(np.any(b.super_singular))))
    if not segments:
        raise NoPathError('no path: start and goal have the same shape parameters in tree '
                          f'{chart.tree.label} but are different states')
    looked = len(segments) * timing.COARSE_POINTS     # the first look, then the timing
    if looked > timing.point_cap(chart.n):
        raise NoPathError(f'no path within the point cap: {len(segments)} segments need '
                          f'{looked} points for a first look, over the '
                          f'{timing.point_cap(chart.n)} allowed at {chart.n} creases')
    waypoints = np.array(points)
    segment_signs = np.array([s.signs for s in segments])
    why = _coarse_violation(chart, waypoints, segment_signs, (a, b), settings)
    if why is not None:
        raise NoPathError(f'no valid path: {why}')
    stratum = np.concatenate([segment_signs[:1], segment_signs])
    waypoint_signs = np.where(chart.stretch.singular(waypoints), 0, stratum).astype(np.int8)
    trajectory = timing.parametrise(chart, waypoints, segment_signs, settings.max_velocity,
                                    settings.max_acceleration, settings.joint_names,
                                    settings.resolution, ends=(a, b))
    return Piece(waypoints, waypoint_signs, tuple(segments), trajectory)


def _limit_miss(chart: SingleVertexFold, end: Deformations, near: np.ndarray,
                signs: np.ndarray) -> float:
    """How far the chart's limit at a super-singular end is from the exact end state, rad.

    The chart is probed at ``d`` and ``4 d`` along the leg from the end, and the limit
    extrapolated as ``2 rho(d) - rho(4 d)`` (exact for ``a + b sqrt(d)``).
    """
    step = near - end.diagonals
    scale = min(_PROBE, 0.125 * float(np.max(np.abs(step)))) / float(np.max(np.abs(step)))
    probes = end.diagonals + np.array([[scale], [4 * scale]]) * step
    with np.errstate(invalid='ignore', divide='ignore'):
        rho = Deformations(chart, probes, np.broadcast_to(signs, (2, len(signs)))).fold_angles
    near_end = rho[0] + 2 * np.pi * np.round((end.fold_angles - rho[0]) / (2 * np.pi))
    far = rho[1] + 2 * np.pi * np.round((near_end - rho[1]) / (2 * np.pi))
    return float(np.max(np.abs(2 * near_end - far - end.fold_angles)))


def _coarse_violation(chart: SingleVertexFold, waypoints: np.ndarray, signs: np.ndarray,
                      ends: Tuple[Deformations, Deformations],
                      settings: Settings) -> Optional[str]:
    """Why a piece is invalid on a coarse look, or None (the full check comes later)."""
    for end, near, sign in ((ends[0], waypoints[1], signs[0]),
                            (ends[1], waypoints[-2], signs[-1])):
        if np.any(end.super_singular) and _limit_miss(chart, end, near, sign) > LIMIT_TOLERANCE:
            return (f'in tree {chart.tree.label} the straight approach to a super-singular end '
                    'leads to another state')
    q, points = timing.sample_path(chart, waypoints, signs, ends)
    physical = settings.physical
    side = arrival_miss(q[-1], ends[1].fold_angles, settings.free_side)
    if physical and side.max() > TOLERANCE:
        k = int(np.argmax(side))
        return (f'crease {k} arrives at {np.degrees(q[-1, k]):+.6g} deg instead of '
                f'{np.degrees(ends[1].fold_angles[k]):+.6g} deg (from the other side of the '
                'fully folded state; coarse look)')
    found = violations(q, chart.assignment, tol=TOLERANCE)
    if found is not None and found.kind != 'jump' and (physical or found.kind != 'through_pi'):
        return found.message + ' (coarse look)'
    return path_collision(points) if physical else None


def _quads(fold: SingleVertexFold) -> List[Tuple[int, ...]]:
    """Per diagonal, the vertices of its two triangles: the creases it moves."""
    tri = fold.tree.triangles
    return [tuple(sorted(set(tri[a].tolist()) | set(tri[b].tolist())))
            for a, b in fold.tree.diagonal_triangles]


def _segments(fold: SingleVertexFold, legs, method: str, super_singular: Tuple[bool, bool]):
    """Waypoints and segments of the legs, each straight or split into Manhattan moves.

    ``auto`` takes a direct order of single-diagonal moves where one exists and a straight
    leg elsewhere; ``manhattan`` also goes through the interior when it must.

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
                splits = 0 if method == 'auto' else manhattan.MAX_SPLITS
                corners, kind = manhattan.moves(fold.stretch, a, b, splits), 'manhattan'
            except NoPathError:
                if method == 'manhattan':
                    raise
        for corner in corners:
            moved = np.flatnonzero(np.abs(corner - points[-1]) > manhattan.SAME)
            if moved.size == 0:
                continue
            creases = sorted(set().union(*(quads[j] for j in moved)))
            segments.append(Segment(kind, signs, tuple(moved.tolist()), tuple(creases), fold))
            points.append(corner)
    return points, segments
