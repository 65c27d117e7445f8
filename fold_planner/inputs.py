"""Validation of user input shared by the fold model: sector angles and batches of values."""

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.tolerances import TOLERANCE


def validate_sector_angles(sector_angles) -> np.ndarray:
    """Check sector angles (rad) and return them as a float array of shape (n,).

    Raises
    ------
    FoldInputError
        Not 1-D, fewer than 3, not finite, ``<= 0``, or ``>= pi``.  At exactly
        ``pi`` the two creases of the panel are antipodal and do not fix the
        panel's plane (its normal is undefined), so such folds are rejected.
    """
    try:
        alpha = np.asarray(sector_angles, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'sector_angles: {sector_angles!r} is not a list of numbers') \
            from None
    if alpha.ndim != 1 or alpha.size < 3:
        raise FoldInputError(f'sector_angles: need n >= 3 angles in a flat list, got shape '
                             f'{alpha.shape}')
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
