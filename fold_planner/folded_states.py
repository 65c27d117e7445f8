"""Flat-folded states: every crease at 0 or +-pi, all creases on one great circle.

Such a state is super-singular in most construction trees (two creases coincide or
oppose), so it is built in closed form from its fold angles rather than by placement.
Panel ``i`` lies in the base plane facing up (``e[i] = +1``) or down (``-1``); a crease at
+-pi turns the next panel over, ``e[i] = -e[i-1]``, one at 0 keeps it.  Crease ``i`` then
points at angle ``phi[i] = sum_{j < i} e[j] alpha[j]`` in the base plane, and the state
exists iff the polygon closes: ``sum_j e[j] alpha[j] = 0 (mod 2 pi)`` and the crease count
at +-pi is even.  Its panels can be stacked without penetrating only if the valleys and
mountains among the folded creases differ by two (Maekawa's theorem).
"""

import numpy as np

from fold_planner.errors import FoldInputError, GoalUnreachableError
from fold_planner.tolerances import ANGLE_ROUNDING, ROUNDING
from fold_planner.vertex_fold import Deformations, SingleVertexFold


def is_flat_folded(fold_angles: np.ndarray) -> bool:
    """Whether every fold angle (shape (n,), rad) is 0 or +-pi within ANGLE_ROUNDING."""
    rho = np.abs(np.asarray(fold_angles, dtype=float))
    return bool(np.all((rho <= ANGLE_ROUNDING) | (np.abs(rho - np.pi) <= ANGLE_ROUNDING)))


def flat_folded(fold: SingleVertexFold, fold_angles) -> Deformations:
    """The flat-folded state with the given fold angles, exact.

    Parameters
    ----------
    fold : SingleVertexFold
    fold_angles : array_like, shape (n,)
        Each 0 or +-pi (within ANGLE_ROUNDING), rad; +pi is a valley fold onto the
        panel's normal side, -pi a mountain fold.

    Returns
    -------
    Deformations
        Crease directions in the base plane and fold angles exactly 0 or +-pi.

    Raises
    ------
    FoldInputError
        A fold angle is neither 0 nor +-pi.
    GoalUnreachableError
        These creases cannot all lie flat: the folded polygon does not close.
    """
    rho = np.asarray(fold_angles, dtype=float)
    if rho.shape != (fold.n,) or not is_flat_folded(rho):
        raise FoldInputError(f'fold_angles: a flat-folded state needs {fold.n} angles, each 0 '
                             f'or +-pi, got {np.round(np.degrees(rho), 6).tolist()} deg')
    folded = np.abs(rho) > 0.5 * np.pi
    exact = np.where(folded, np.where(rho > 0, np.pi, -np.pi), 0.0)
    turn = np.where(folded[1:], -1.0, 1.0)
    facing = np.concatenate([[1.0], np.cumprod(turn)])              # e[i], panel 0 up
    steps = facing * fold.sector_angles
    phi = np.concatenate([[0.0], np.cumsum(steps[:-1])])
    gap = np.pi - np.mod(np.pi - steps.sum(), 2 * np.pi)            # wrapped to (-pi, pi]
    valleys, mountains = int(np.sum(exact > 0)), int(np.sum(exact < 0))
    why = None
    if (valleys + mountains) % 2:
        why = f'an odd number ({valleys + mountains}) of creases is folded'
    elif abs(gap) > ROUNDING * fold.n:
        why = f'the folded sectors leave a gap of {np.degrees(gap):.6g} deg'
    elif valleys + mountains and abs(valleys - mountains) != 2:
        why = (f'{valleys} valleys and {mountains} mountains: a flat-folded vertex has two '
               'more of one than of the other (Maekawa), else its panels penetrate')
    if why is not None:
        shown = ', '.join(f'{c}: {np.degrees(a):+.0f}' for c, a in enumerate(exact))
        raise GoalUnreachableError(f'goal: fold angles {shown} deg cannot all lie flat: {why}')
    points = np.stack([np.cos(phi), np.sin(phi), np.zeros(fold.n)], axis=-1)
    return fold.configuration(points, exact)
