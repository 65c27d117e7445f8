"""Flat-folded states: every crease at 0 or +-pi, all creases on one great circle.

Such a state is super-singular in most construction trees (two creases coincide or
oppose), so it is built in closed form from its fold angles rather than by placement.
Panel ``i`` lies in the base plane facing up (``e[i] = +1``) or down (``-1``); a crease at
+-pi turns the next panel over, ``e[i] = -e[i-1]``, one at 0 keeps it.  Crease ``i`` then
points at angle ``phi[i] = sum_{j < i} e[j] alpha[j]`` in the base plane, and the state
exists iff the polygon closes: ``sum_j e[j] alpha[j] = 0 (mod 2 pi)`` and the crease count
at +-pi is even.  Its panels can be stacked without penetrating only if the valleys and
mountains among the folded creases satisfy Maekawa's count for the winding of the layers
(``_impossible``).
"""

from typing import Optional

import numpy as np

from fold_planner.errors import FoldInputError, GoalUnreachableError
from fold_planner.inputs import shown
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import ANGLE_ROUNDING, TOLERANCE


def _impossible(exact: np.ndarray, total: float, sectors: np.ndarray) -> Optional[str]:
    """Why a flat-folded state with fold angles ``exact`` (0 or +-pi) and signed sector sum
    ``total`` (rad) cannot exist or cannot be stacked, or None.

    The folded sectors must close, ``total = 2 pi w``.  The stacked layers then form a
    closed curve that turns by +-pi at each fold and winds ``w`` times around the apex:
    ``w = 0`` needs two more valleys than mountains or the reverse (Maekawa), ``|w| = 1``
    (the flat state of a developable vertex, or a conical vertex folded) as many of each,
    and ``|w| >= 2`` cannot be stacked at all.
    """
    valleys, mountains = int(np.sum(exact > 0)), int(np.sum(exact < 0))
    winding = int(np.round(total / (2 * np.pi)))
    gap = total - 2 * np.pi * winding
    if (valleys + mountains) % 2:
        return f'an odd number ({valleys + mountains}) of creases is folded'
    if abs(gap) > TOLERANCE * len(sectors):
        return (f'the folded sectors leave a gap of {np.degrees(gap):.6g} deg (rounded '
                'input is snapped only for the flat state and Kawasaki\'s alternating sum)')
    if abs(winding) >= 2:
        return f'the layers would wind {abs(winding)} times around the vertex'
    wanted = 2 if winding == 0 else 0
    if abs(valleys - mountains) != wanted:
        rule = 'two more of one than of the other (Maekawa)' if wanted else 'as many of each'
        return (f'{valleys} valleys and {mountains} mountains: a flat-folded vertex whose '
                f'layers wind {abs(winding)} times has {rule}, else its panels penetrate')
    if winding == 0 and not _crimps(exact, sectors):
        return ('no layer order stacks these panels: a sector smaller than both its '
                'neighbours has two creases of the same sign (big-little-big), and crimping '
                'does not reduce the vertex to one fold')
    return None


def _crimps(exact: np.ndarray, sectors: np.ndarray) -> bool:
    """Whether a flat-folded vertex (fold angles 0 or +-pi, sector angles rad) reduces by
    crimps to a single fold: repeatedly, a sector no larger than both neighbours whose two
    creases have opposite signs is folded away (its neighbours merge); the last two creases
    must have the same sign (Bern and Hayes' test for one vertex).  Creases at 0 merge
    their sectors first."""
    folded = np.flatnonzero(exact != 0)
    signs = list(np.sign(exact[folded]))
    edges = np.concatenate([[0.0], np.cumsum(sectors)])
    angles = list(np.diff(np.append(edges[folded], edges[folded[0]] + edges[-1])))
    while len(signs) > 2:
        m = len(signs)
        pick = [i for i in range(m) if signs[i] != signs[(i + 1) % m]
                and angles[i] <= min(angles[i - 1], angles[(i + 1) % m]) + TOLERANCE]
        if not pick:
            return False
        order = [(pick[0] - 1 + k) % m for k in range(m)]    # sectors i-1, i, i+1, ...
        a = [angles[j] for j in order]
        signs = [signs[order[0]]] + [signs[j] for j in order[3:]]
        angles = [a[0] - a[1] + a[2]] + a[3:]
    return len(signs) == 2 and signs[0] == signs[1]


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
                             f'or +-pi, got [{shown(np.degrees(rho))}] deg')
    folded = np.abs(rho) > 0.5 * np.pi
    exact = np.where(folded, np.where(rho > 0, np.pi, -np.pi), 0.0)
    turn = np.where(folded[1:], -1.0, 1.0)
    facing = np.concatenate([[1.0], np.cumprod(turn)])              # e[i], panel 0 up
    steps = facing * fold.sector_angles
    phi = np.concatenate([[0.0], np.cumsum(steps[:-1])])
    why = _impossible(exact, steps.sum(), fold.sector_angles)
    if why is not None:
        listed = ', '.join(f'{c}: {np.degrees(a):+.0f}' for c, a in enumerate(exact[:12]))
        more = f', ... ({fold.n} creases)' if fold.n > 12 else ''
        raise GoalUnreachableError(f'goal: fold angles {listed}{more} deg cannot all lie flat: '
                                   f'{why}')
    points = np.stack([np.cos(phi), np.sin(phi), np.zeros(fold.n)], axis=-1)
    return fold.configuration(points, exact)
