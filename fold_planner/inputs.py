"""Validation of user input shared by the fold model: sector angles, batches of values and
fold-angle targets."""

from typing import List, Mapping, Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.budget import check_work, MAX_CREASES
from fold_planner.errors import FoldInputError
from fold_planner.tolerances import ANGLE_ROUNDING, TOLERANCE


def validate_sector_angles(sector_angles) -> np.ndarray:
    """Check sector angles (rad) and return them as a float array of shape (n,).

    Raises
    ------
    FoldInputError
        Not 1-D, fewer than 3 or more than ``budget.MAX_CREASES``, not finite, ``<= 0``,
        or ``>= pi``.  At exactly ``pi`` the two creases of the panel are antipodal and do
        not fix the panel's plane (its normal is undefined), so such folds are rejected.
    """
    try:
        alpha = np.asarray(sector_angles, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'sector_angles: {sector_angles!r} is not a list of numbers') \
            from None
    if alpha.ndim != 1 or alpha.size < 3:
        raise FoldInputError(f'sector_angles: need n >= 3 angles in a flat list, got shape '
                             f'{alpha.shape}')
    check_work('sector_angles', alpha.size, MAX_CREASES, 'creases')
    bad = np.flatnonzero(~np.isfinite(alpha))
    if bad.size:
        raise FoldInputError(f'sector_angles[{bad[0]}] = {float(alpha[bad[0]])} is not finite')
    bad = np.flatnonzero(alpha < TOLERANCE)
    if bad.size:
        raise FoldInputError(f'sector_angles[{bad[0]}] = {float(alpha[bad[0]])} rad must be > 0 '
                             f'(at least {TOLERANCE} rad, so that the panel has a plane)')
    bad = np.flatnonzero(alpha >= np.pi - TOLERANCE)
    if bad.size:
        i = bad[0]
        reason = ('is pi: its two creases are antipodal and do not fix the plane of panel '
                  f'{i}' if alpha[i] <= np.pi + TOLERANCE else 'exceeds pi (a major panel)')
        raise FoldInputError(f'sector_angles[{i}] = {float(alpha[i])} rad {reason}; sector angles '
                             'must lie in (0, pi)')
    return alpha


def positive_values(values, name: str, n: Optional[int] = None) -> np.ndarray:
    """A flat float array of finite values ``>= TOLERANCE`` (lengths in m, radii), shape (n,)
    (``n`` given) or (>= 3,) with at most ``budget.MAX_CREASES``; a FoldInputError naming
    ``name`` otherwise."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'{name}: {values!r} is not a list of numbers') from None
    if arr.ndim != 1 or (arr.size < 3 if n is None else arr.size != n):
        want = 'n >= 3' if n is None else f'{n}'
        raise FoldInputError(f'{name}: need {want} values in a flat list, got shape {arr.shape}')
    check_work(name, arr.size, MAX_CREASES, 'values')
    bad = np.flatnonzero(~np.isfinite(arr) | (arr < TOLERANCE))
    if bad.size:
        raise FoldInputError(f'{name}[{bad[0]}] = {float(arr[bad[0]])} must be a finite value '
                             f'>= {TOLERANCE}')
    return arr


def as_batch(values, width: int, name: str) -> np.ndarray:
    """Array of shape (..., width) from user input, or a FoldInputError naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'{name}: {values!r} is not numeric') from None
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise FoldInputError(f'{name}: expected {width} values per deformation, got shape '
                             f'{arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise FoldInputError(f'{name}: values must be finite')
    return arr


def sample_request(count, method: str, methods, n: int, rng) -> np.random.Generator:
    """Check a sampling request of ``count`` deformations of ``n`` points by ``method`` (one
    of ``methods``) against ``budget.MAX_SAMPLES`` and the work caps; the Generator of
    ``rng`` (a Generator, a seed or None)."""
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool) \
            or not 1 <= count <= budget.MAX_SAMPLES:
        raise FoldInputError(f'count: {count!r} must be an integer in [1, {budget.MAX_SAMPLES}]')
    if method not in methods:
        raise FoldInputError(f"method: {method!r} is not one of {', '.join(methods)}")
    cap = budget.MAX_LP_SAMPLE_WORK if method == 'lp' else budget.MAX_SAMPLE_WORK
    check_work('count', int(count) * n, cap,
               f'crease-deformations ({count} samples x {n} creases'
               + (', one LP each)' if method == 'lp' else ')'))
    try:
        return np.random.default_rng(rng)
    except (TypeError, ValueError):
        raise FoldInputError(f'rng: {rng!r} is neither a numpy Generator nor a seed') from None


#: Most values a message shows.
SHOWN = 12


def shown(values, digits: int = 6) -> str:
    """Values for a message, ``', '``-separated: the first ``SHOWN`` and how many more."""
    values = np.asarray(values, dtype=float).ravel()
    text = ', '.join(f'{v:.{digits}g}' for v in values[:SHOWN])
    return text + (f', ... ({len(values)} values)' if len(values) > SHOWN else '')


def as_directions(values, n: int) -> np.ndarray:
    """Unit crease directions of shape (..., n, 3) from user input, or a FoldInputError."""
    try:
        points = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError('crease_directions: not an array of 3-vectors') from None
    if points.ndim < 2 or points.shape[-2:] != (n, 3):
        raise FoldInputError(f'crease_directions: expected shape (..., {n}, 3), got '
                             f'{points.shape}')
    norms = np.linalg.norm(points, axis=-1, keepdims=True)
    if not np.all(np.isfinite(points)) or np.any(norms < 1e-12):
        raise FoldInputError('crease_directions: vectors must be finite and non-zero')
    return points / norms


def fold_angle_targets(fold_angles, n: int) -> Tuple[np.ndarray, np.ndarray]:
    """Creases (m,) and target fold angles (m,) of a fold-angle goal, rad in ``[-pi, pi]``.

    ``fold_angles`` maps crease indices to angles (a dict, or pairs).  Targets within
    ``ANGLE_ROUNDING`` of 0 or +-pi are exactly flat or fully folded (``-pi`` stays ``-pi``,
    a mountain fold; ``pi + 1e-7`` is ``pi``, rounded input).

    Raises
    ------
    FoldInputError
        An empty goal, a crease that is not an index ``0 .. n - 1`` or is named twice, or
        an angle that is not a finite number in ``[-pi, pi]`` rad; the message names
        ``goal.fold_angles[crease]`` and the allowed range.
    """
    items = fold_angles.items() if isinstance(fold_angles, Mapping) else fold_angles
    try:
        pairs = [(crease, angle) for crease, angle in items]
    except (TypeError, ValueError):
        raise FoldInputError('goal.fold_angles: give {crease index: fold angle in rad}, got '
                             f'{fold_angles!r}') from None
    if not pairs:
        raise FoldInputError('goal.fold_angles: give at least one crease and its fold angle')
    creases: List[int] = []
    target = []
    for crease, angle in pairs:
        creases.append(_crease_index(crease, n, creases))
        target.append(_target_angle(crease, angle))
    target = np.array(target)
    target = np.where(np.abs(target) <= ANGLE_ROUNDING, 0.0, target)
    folded = np.abs(np.abs(target) - np.pi) <= ANGLE_ROUNDING
    return np.array(creases, dtype=int), np.where(folded, np.copysign(np.pi, target), target)


def _crease_index(crease, n: int, seen: List[int]) -> int:
    """``crease`` as an index ``0 .. n - 1`` not in ``seen``, or a FoldInputError."""
    if isinstance(crease, bool) or not isinstance(crease, (int, np.integer)) \
            or not 0 <= crease < n:
        raise FoldInputError(f'goal.fold_angles: crease {crease!r} is not a crease index in '
                             f'[0, {n - 1}]')
    if int(crease) in seen:
        raise FoldInputError(f'goal.fold_angles: crease {int(crease)} is named twice')
    return int(crease)


def _target_angle(crease, angle) -> float:
    """A target angle as a float in ``[-pi, pi]`` (ANGLE_ROUNDING beyond is +-pi), rad."""
    try:
        value = None if isinstance(angle, (bool, str, bytes)) else float(angle)
    except (TypeError, ValueError):
        value = None
    if value is None or not np.isfinite(value) or abs(value) > np.pi + ANGLE_ROUNDING:
        raise FoldInputError(f'goal.fold_angles[{crease}] = {angle!r}: a fold angle must be a '
                             'finite number of rad in [-pi, pi] (+pi valley and -pi mountain '
                             'fully folded)')
    return float(np.clip(value, -np.pi, np.pi))
