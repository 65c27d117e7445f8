"""Time parametrisation: a piecewise-straight path in DStretch to a crease-angle trajectory.

Each segment of the path is straight in shape parameters, ``beta(u) = (1 - u) a + u b`` with
fixed signs, and the trajectory comes to rest at every waypoint (the crease-angle path has a
corner there).  Near a singular end the fold angles behave like ``sqrt(s + 1 - u)`` for a
small slack ``s`` there: they move fast while the diagonals hardly move.  (Slacks are linear
along a segment, so this happens only at its ends.)  The segment parameter is therefore
warped, ``u = sin^2(pi v / 2)``: ``1 - u ~ (1 - v)^2`` near the ends, so the fold angles are
smooth functions of ``v`` however close to singular the ends are.  The grid in ``v``
equidistributes the fold-angle motion (largest crease change per step), refined where a
pilot grid shows fast motion, and every step still longer than ``resolution`` is then split:
no fold angle moves more than ``resolution`` between points (measured, not estimated), and
slow stretches get few points.  The first and last step of every segment are split into
shorter ones (``_GRADING``), where the speed leaves and reaches rest.  A plan needing more
than ``point_cap(n)`` points is refused as soon as the count is known, never coarsened.

The timing of each segment (:mod:`fold_planner.planning.speed_profile`) runs along the
joint-space arc length of its points: a speed profile under per-crease velocity and
acceleration limits, smooth and jerk-limited at rest, and the velocities and
accelerations of the points are those of the spline that ros2_control's
joint_trajectory_controller fits through them (quintic or cubic), slowed down where
that spline would exceed a limit.  Every rest point has zero velocity and acceleration,
and consecutive points are at least ``speed_profile.MIN_INTERVAL`` apart.

Requests are checked against documented ranges (``RESOLUTION_RANGE``, ``VELOCITY_RANGE``,
``ACCELERATION_RANGE``, ``MAX_TRAJECTORY_POINTS``, ``MAX_TRAJECTORY_VALUES``); within them
no time, velocity or acceleration can be NaN, infinite or out of order.
"""

from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.planning.speed_profile import rest_to_rest
from fold_planner.systems.vertex_fold import Deformations

#: Default largest fold-angle change between consecutive trajectory points, rad.
RESOLUTION = 0.02
#: Accepted resolutions, rad.  Below 1e-4 rad (0.006 deg, far finer than any fold-angle
#: sensor) a fold motion of pi would need more points than ``MAX_TRAJECTORY_POINTS`` allows;
#: above 0.5 rad a step is no longer small against the fold angles' range of 2 pi.
RESOLUTION_RANGE = (1e-4, 0.5)
#: Accepted per-crease velocity limits, rad/s: 1e-3 rad/s folds pi in under an hour, 1e3
#: rad/s is beyond any actuator.  With the acceleration range, ``v_max / a_max`` stays in
#: [1e-7, 1e6] s, a square of a limit summed over ``budget.MAX_CREASES`` creases below
#: 1e10, and a plan's duration far below the 1e7 s at which an interval of
#: ``speed_profile.MIN_INTERVAL`` would vanish in float64: nothing overflows or underflows.
VELOCITY_RANGE = (1e-3, 1e3)
#: Accepted per-crease acceleration limits, rad/s^2 (see ``VELOCITY_RANGE``).
ACCELERATION_RANGE = (1e-3, 1e4)
#: Most points of one plan's trajectory, and most points x creases (memory: a point of an
#: n-crease fold holds about 6 n floats).
MAX_TRAJECTORY_POINTS, MAX_TRAJECTORY_VALUES = 200_000, 4_000_000
#: Fewest points per segment before the grading at its ends.
MIN_POINTS = 9
#: Points per segment of the planner's first, coarse look at a path.
COARSE_POINTS = 33
_LIMITS = {'max_velocity': (VELOCITY_RANGE, 'rad/s'),
           'max_acceleration': (ACCELERATION_RANGE, 'rad/s^2')}
#: Fractions of a step at which the first and last step of a segment are split: short
#: steps at rest let the speed leave and reach it with zero acceleration quickly.
_GRADING = (0.25, 0.5)
#: Regridding passes after the pilot grid, then rounds that split the steps still too long.
_PASSES, _SPLITS = 4, 6
#: Narrowest interval of the segment parameter that is split, of 1: a step still too long
#: there is a jump of the fold angles, not a fast motion.
_NARROWEST = 1e-12
#: Share of the resolution spread evenly over a segment so that still stretches get points.
_FLOOR = 1e-3


@dataclass(frozen=True)
class JointMotion:
    """Timed joint points: what a JointTrajectory message carries.

    Attributes
    ----------
    joint_names : tuple of str, length n
    time_from_start : ndarray, shape (N,)
        Seconds, strictly increasing, starting at 0.
    positions, velocities, accelerations : ndarray, shape (N, n)
        Fold angles (rad, unwrapped along the trajectory), rad/s, rad/s^2.
    """

    joint_names: Tuple[str, ...]
    time_from_start: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    @property
    def duration(self) -> float:
        """Time of the last point, s."""
        return float(self.time_from_start[-1])


@dataclass(frozen=True)
class Trajectory(JointMotion):
    """A time-parametrised crease-angle trajectory, every point a valid deformation.

    Attributes
    ----------
    joint_names, time_from_start, positions, velocities, accelerations
        As in :class:`JointMotion`.
    diagonals : ndarray, shape (N, n - 3)
        Shape parameters of every point in the plan's chart, rad.
    signs : ndarray of int8, shape (N, n - 2)
        Stratum signs (+1 / -1) of the segment each point belongs to.
    segment : ndarray of int, shape (N,)
        Segment index of every point (a waypoint belongs to the segment it ends).
    crease_directions : ndarray, shape (N, n, 3)
        Unit crease directions of every point in the base panel's frame.
    time_optimal_bound : float
        Lower bound on the duration of any trajectory along this path within
        the limits, s: per segment, the rest-to-rest bang-bang time of the
        crease that moves furthest.
    """

    diagonals: np.ndarray
    signs: np.ndarray
    segment: np.ndarray
    crease_directions: np.ndarray
    time_optimal_bound: float

    def state_at(self, t: float) -> Tuple[np.ndarray, np.ndarray]:
        """Shape parameters (n - 3,) and signs (n - 2,) at time ``t`` (s), clamped.

        Between two points the shape parameters are interpolated linearly in
        time, which stays on the straight segment of the later point (a
        waypoint also starts the next segment), with that segment's signs:
        triangles that flip at the waypoint are singular there.
        """
        times = self.time_from_start
        if len(times) == 1 or t <= 0.0:
            return self.diagonals[0], self.signs[0]
        j = int(np.clip(np.searchsorted(times, t, side='right'), 1, len(times) - 1))
        w = min(1.0, (t - times[j - 1]) / (times[j] - times[j - 1]))
        beta = (1 - w) * self.diagonals[j - 1] + w * self.diagonals[j]
        return beta, self.signs[j]


def _numbers(value, field: str) -> np.ndarray:
    """``value`` (a number or a list of numbers) as a 1-D float array."""
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError, OverflowError):
        arr = np.empty((0, 0))
    if arr.ndim != 1:
        raise FoldInputError(f'{field}: {str(value)[:60]!r} is not a number or a list of '
                             'numbers')
    return arr


def _check_range(arr: np.ndarray, field: str, bounds: Tuple[float, float], unit: str) -> None:
    """FoldInputError naming ``field`` and ``bounds`` unless every value is within them."""
    bad = ~((arr >= bounds[0]) & (arr <= bounds[1]))            # NaN is bad too
    if np.any(bad):
        k = int(np.argmax(bad))
        where = f' (crease {k})' if arr.size > 1 else ''
        raise FoldInputError(f'{field}: {float(arr[k]):g} {unit}{where} is not in '
                             f'[{bounds[0]:g}, {bounds[1]:g}] {unit}')


def limits(value, n: int, name: str) -> np.ndarray:
    """Per-crease limit of shape (n,) from a scalar or n values, each in its range.

    ``name`` is ``'max_velocity'`` (``VELOCITY_RANGE``, rad/s) or ``'max_acceleration'``
    (``ACCELERATION_RANGE``, rad/s^2).
    """
    bounds, unit = _LIMITS[name]
    arr = _numbers(value, name)
    if arr.size not in (1, n):
        raise FoldInputError(f'{name}: give one value or {n} (one per crease), got {arr.size}')
    _check_range(arr, name, bounds, unit)
    return np.broadcast_to(arr, (n,)).astype(float)


def check_resolution(resolution) -> float:
    """``resolution`` as a float, or FoldInputError unless it is one number in
    ``RESOLUTION_RANGE`` (rad)."""
    arr = _numbers(resolution, 'resolution')
    if arr.size != 1 or np.ndim(resolution) > 0:
        raise FoldInputError(f'resolution: give one number in [{RESOLUTION_RANGE[0]:g}, '
                             f'{RESOLUTION_RANGE[1]:g}] rad, got {arr.size}')
    _check_range(arr, 'resolution', RESOLUTION_RANGE, 'rad')
    return float(arr[0])


def point_cap(n: int) -> int:
    """Most trajectory points of one plan of an ``n``-crease fold."""
    return min(MAX_TRAJECTORY_POINTS, MAX_TRAJECTORY_VALUES // n)


def check_points(points: float, n: int, resolution: float) -> None:
    """FoldInputError naming ``resolution`` when ``points`` (needed, or a lower bound)
    exceed ``point_cap(n)``."""
    budget.check_work('resolution', points, point_cap(n),
                      f'trajectory points needed at {resolution:g} rad ({n} creases)')


def _warp(v: np.ndarray) -> np.ndarray:
    """Segment parameter ``u`` of the uniform grid ``v``: ``u = sin^2(pi v / 2)``."""
    return np.sin(0.5 * np.pi * v) ** 2


def _regrid(v: np.ndarray, steps: np.ndarray, resolution: float) -> np.ndarray:
    """A grid of [0, 1] with about equal fold-angle steps of at most ``resolution``, the
    first and last split at ``_GRADING``.

    ``steps`` (len(v) - 1,) are the largest crease changes between the points of
    ``v``; the motion is taken as linear inside each interval.
    """
    motion = np.concatenate([[0.0], np.cumsum(steps + _FLOOR * resolution * np.diff(v))])
    count = max(MIN_POINTS, int(np.ceil(motion[-1] / resolution * 1.05)) + 1)
    even = np.linspace(0.0, 1.0, count)
    graded = np.asarray(_GRADING) * even[1]
    at = np.concatenate([even[:1], graded, even[1:-1], 1.0 - graded[::-1], even[-1:]])
    return np.interp(at * motion[-1], motion, v)


def _split(v: np.ndarray, steps: np.ndarray, resolution: float) -> np.ndarray:
    """``v`` with every interval whose step (``steps``, (len(v) - 1,)) exceeds
    ``resolution`` split evenly into enough parts, unless narrower than ``_NARROWEST``."""
    width = np.diff(v)
    parts = np.where((steps > resolution) & (width > _NARROWEST),
                     np.ceil(steps / resolution * 1.05), 1.0).astype(int)
    extra = parts - 1
    offsets = np.arange(int(extra.sum())) - np.repeat(np.cumsum(extra) - extra, extra) + 1
    inner = np.repeat(v[:-1], extra) + offsets * np.repeat(width / parts, extra)
    return np.sort(np.concatenate([v, inner]))


def _fine_grids(fold, evaluate, count: int, resolution: float):
    """Grids of ``count`` segments on which no fold angle moves more than ``resolution``
    between points, and their evaluation: the pilot grid equidistributed over
    ``_PASSES``, then steps still too long split.

    Raises
    ------
    FoldInputError
        More points than ``point_cap`` (naming ``resolution``), as soon as known.
    NoPathError
        A step that no split shortens: the fold angles jump.
    """
    grids: List[np.ndarray] = [np.linspace(0.0, 1.0, COARSE_POINTS)] * count
    evaluation = evaluate(grids)
    for attempt in range(_PASSES + _SPLITS):
        coarse = ~(_longest(evaluation) <= resolution)          # NaN: undetermined
        if attempt and not np.any(coarse):
            return grids, evaluation
        refine = _regrid if attempt < _PASSES else _split
        grids = [refine(v, s, resolution) if c or not attempt else v
                 for v, s, c in zip(grids, evaluation[-1], coarse)]
        check_points(sum(len(v) - 1 for v in grids) + 1, fold.n, resolution)
        budget.check()
        evaluation = evaluate(grids)
    longest = _longest(evaluation)
    if np.all(longest <= resolution):
        return grids, evaluation
    j = int(np.argmax(~(longest <= resolution)))
    raise NoPathError(f'no valid path: in tree {fold.tree.label} a fold angle jumps by '
                      f'{np.degrees(longest[j]):.4g} deg within segment {j} (more than the '
                      f'resolution {np.degrees(resolution):.4g} deg however finely sampled)')


def _longest(evaluation) -> np.ndarray:
    """Largest fold-angle step of every segment (K,) of an evaluation, rad."""
    return np.array([s.max() for s in evaluation[-1]])


def _bang_bang(distance: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> np.ndarray:
    """Shortest rest-to-rest time to move ``distance`` within ``vmax``, ``amax``; s."""
    cruise = distance >= vmax ** 2 / amax
    return np.where(cruise, distance / vmax + vmax / amax, 2.0 * np.sqrt(distance / amax))


def time_optimal_bound(q: np.ndarray, counts: np.ndarray, vmax: np.ndarray,
                       amax: np.ndarray) -> float:
    """Sum over segments of the rest-to-rest time of the crease that moves furthest, s.

    ``q`` (M, n) are the concatenated points of segments of ``counts`` (K,) points each.
    """
    starts = np.cumsum(counts) - counts
    steps = np.abs(np.diff(q, axis=0))
    steps[starts[1:] - 1] = 0.0             # from one segment's end to the next's start
    moved = np.add.reduceat(steps, starts, axis=0)
    return float(np.sum(np.max(_bang_bang(moved, vmax, amax), axis=-1)))


def _evaluator(fold, waypoints: np.ndarray, signs: np.ndarray, ends: Tuple[Deformations, ...]):
    """Fold angles (unwrapped) and crease directions at grid points of the segments.

    The path's first and last points take the exact states ``ends`` (start, goal): there
    the chart may be super-singular, and a crease at +-pi keeps the side it folded from.
    """
    def evaluate(grids):
        counts = [len(v) for v in grids]
        u = _warp(np.concatenate(grids))
        seg = np.repeat(np.arange(len(grids)), counts)
        beta = (1 - u)[:, None] * waypoints[seg] + u[:, None] * waypoints[seg + 1]
        batch = Deformations(fold, beta, signs[seg])
        with np.errstate(invalid='ignore', divide='ignore'):   # super-singular ends
            points, rho = batch.crease_directions.copy(), batch.fold_angles.copy()
        for row, end in zip((0, -1), ends):
            points[row], rho[row] = end.crease_directions, end.fold_angles
        q = np.unwrap(rho, axis=0)
        if ends:        # exact end values, on the side of +-pi the unwrapping puts them
            q[-1] = rho[-1] + 2 * np.pi * np.round((q[-1] - rho[-1]) / (2 * np.pi))
        steps = np.abs(np.diff(q, axis=0)).max(axis=-1)
        per_segment = np.split(steps, np.cumsum(counts)[:-1])     # drops the joins below
        return seg, beta, q, points, [s[:len(v) - 1] for s, v in zip(per_segment, grids)]
    return evaluate


def sample_path(fold, waypoints: np.ndarray, signs: np.ndarray, ends: Tuple[Deformations, ...],
                count: int = COARSE_POINTS) -> Tuple[np.ndarray, np.ndarray]:
    """Unwrapped fold angles (N, n) and crease directions (N, n, 3) at ``count`` evenly
    spaced (warped) points per segment, the ends exact: a cheap look at a path."""
    _, _, q, points, _ = _evaluator(fold, waypoints, signs, ends)(
        [np.linspace(0.0, 1.0, count)] * len(signs))
    return q, points


def concatenate(parts: Sequence[Trajectory]) -> Trajectory:
    """One trajectory of consecutive ones, each starting where (and when) the last ended.

    The joint points, at rest in both, are kept once; segment indices run on.
    """
    offsets = np.cumsum([0.0] + [p.duration for p in parts[:-1]])
    segments = np.cumsum([0] + [int(p.segment[-1]) + 1 for p in parts[:-1]])
    cut = [slice(None)] + [slice(1, None)] * (len(parts) - 1)

    def joined(name):
        return np.concatenate([getattr(p, name)[c] for p, c in zip(parts, cut)])
    return Trajectory(
        parts[0].joint_names,
        np.concatenate([p.time_from_start[c] + o for p, c, o in zip(parts, cut, offsets)]),
        joined('positions'), joined('velocities'), joined('accelerations'),
        joined('diagonals'), joined('signs'),
        np.concatenate([p.segment[c] + s for p, c, s in zip(parts, cut, segments)]),
        joined('crease_directions'), float(sum(p.time_optimal_bound for p in parts)))


def parametrise(fold, waypoints: np.ndarray, signs: np.ndarray, max_velocity: np.ndarray,
                max_acceleration: np.ndarray, joint_names: Sequence[str],
                resolution: float = RESOLUTION, ends: Tuple[Deformations, ...] = ()
                ) -> Trajectory:
    """Crease-angle trajectory along straight segments between waypoints.

    Parameters
    ----------
    fold : SingleVertexFold
    waypoints : ndarray, shape (K, n - 3)
        Shape parameters of the waypoints, rad, consecutive ones distinct.
    signs : ndarray of int8, shape (K - 1, n - 2)
        Stratum signs of each segment, +1 / -1.
    max_velocity, max_acceleration : ndarray, shape (n,)
        Per-crease limits, rad/s and rad/s^2.
    joint_names : sequence of str, length n
    resolution : float
        Largest fold-angle change between consecutive points, rad, in
        ``RESOLUTION_RANGE``: no crease moves more than this from one point to the next.
    ends : tuple of Deformations, optional
        The exact start and goal states, used at the path's first and last points.

    Returns
    -------
    Trajectory

    Raises
    ------
    FoldInputError
        A bad ``resolution``, or one that needs more than ``point_cap(n)`` points.
    NoPathError
        The fold angles jump somewhere along the path (no sampling honours the resolution).
    """
    resolution = check_resolution(resolution)
    grids, (seg, beta, q, points, _) = _fine_grids(
        fold, _evaluator(fold, waypoints, signs, ends), len(signs), resolution)
    counts = np.array([len(v) for v in grids])

    times, vel, acc = rest_to_rest(q, np.concatenate(grids), counts, max_velocity,
                                   max_acceleration, _FLOOR * resolution)
    bound = time_optimal_bound(q, counts, max_velocity, max_acceleration)
    # a waypoint ends one segment and starts the next: keep it once, at rest
    keep = np.ones(len(seg), dtype=bool)
    keep[np.cumsum(counts)[:-1]] = False
    return Trajectory(tuple(joint_names), times[keep], q[keep], vel[keep], acc[keep], beta[keep],
                      signs[seg][keep].astype(np.int8), seg[keep], points[keep], bound)


def at_rest(state: Deformations, signs: np.ndarray, joint_names: Sequence[str]) -> Trajectory:
    """The one-point trajectory of a plan whose start is its goal (stratum ``signs``)."""
    zero = np.zeros((1, state.fold.n))
    return Trajectory(tuple(joint_names), np.zeros(1), state.fold_angles[None], zero, zero,
                      state.diagonals[None], signs[None].astype(np.int8),
                      np.zeros(1, dtype=int), state.crease_directions[None], 0.0)
