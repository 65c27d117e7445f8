"""Starts and goals of a plan as exact states of the fold.

A state is a :class:`~fold_planner.vertex_fold.Deformations` that carries its crease
directions and fold angles, so it stays exact where a construction tree is
super-singular (the flat state of 90-90-90-90, fully folded states) and where a crease at
+-pi needs the side it folded from.
"""

from itertools import product
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.folded_states import flat_folded, is_flat_folded
from fold_planner.targets import FoldAngleGoal, solve_fold_angles
from fold_planner.vertex_fold import Deformations, SingleVertexFold

#: Most creases left free by a flat-folded goal whose completions are searched.
_MAX_FREE = 8

Goal = Union[str, FoldAngleGoal, Deformations, Tuple[Sequence[float], Sequence[int]]]


def state_of(fold: SingleVertexFold, value, name: str) -> Deformations:
    """The exact state of a start or goal given as ``'flat'``, a Deformations or a pair.

    Parameters
    ----------
    value : 'flat', Deformations or (diagonals, signs)
        A Deformations of the same vertex (any tree) keeps its crease directions and fold
        angles; ``(diagonals, signs)`` are in ``fold``'s tree.
    name : str
        The field named in errors, ``'start'`` or ``'goal'``.
    """
    try:
        if isinstance(value, str):
            if value != 'flat':
                raise FoldInputError(f"{value!r} is not 'flat', fold angles or a deformation")
            return fold.flat()
        if isinstance(value, Deformations):
            if not np.array_equal(value.fold.sector_angles, fold.sector_angles):
                raise FoldInputError('a deformation of another fold (other sector angles)')
            if value.diagonals.ndim != 1:
                raise FoldInputError(f'give one deformation, got a batch of shape '
                                     f'{value.diagonals.shape[:-1]}')
            return fold.configuration(value.crease_directions, value.fold_angles)
        diagonals, signs = value
        result = fold.forward(diagonals, signs)
    except FoldInputError as err:
        raise type(err)(f'{name}: {str(err).removeprefix("goal: ")}') from None
    except (TypeError, ValueError):
        raise FoldInputError(f"{name}: give 'flat', (diagonals, signs) or a Deformations") \
            from None
    if result.diagonals.ndim != 1:
        raise FoldInputError(f'{name}: give one deformation, got a batch of shape '
                             f'{result.diagonals.shape[:-1]}')
    return result


def goal_state(fold: SingleVertexFold, goal: Goal, start: Deformations,
               rng=0) -> Tuple[Deformations, Optional[float]]:
    """The exact goal state and, for fold-angle goals, the largest fold-angle error (rad).

    A FoldAngleGoal naming every crease at 0 or +-pi is a flat-folded state, built in
    closed form (error 0); other fold-angle goals are solved by inverse kinematics in the
    stratum of the start first, and when that fails a goal of creases at 0 or +-pi is
    completed to a flat-folded state (the other creases at 0 or +-pi).
    """
    if not isinstance(goal, FoldAngleGoal):
        return state_of(fold, goal, 'goal'), None
    angles = goal.fold_angles
    if len(angles) == fold.n and set(angles) == set(range(fold.n)) \
            and is_flat_folded(np.array([angles[i] for i in range(fold.n)], dtype=float)):
        return flat_folded(fold, [angles[i] for i in range(fold.n)]), 0.0
    own = np.where(start.signs == 0, 1, start.signs).astype(np.int8)
    try:
        beta, signs, residual = solve_fold_angles(fold, goal, start.diagonals, own, rng)
        return fold.forward(beta, signs), residual
    except ValueError:
        completed = _flat_folded_completion(fold, angles)
        if completed is None:
            raise
        return completed, 0.0


def _flat_folded_completion(fold: SingleVertexFold, angles: dict) -> Optional[Deformations]:
    """A flat-folded state with the given creases at their 0 / +-pi targets and the others
    at 0 or +-pi as the assignment allows (fewest folded first), or None.

    Inverse kinematics cannot reach such states where every construction tree is
    super-singular there (e.g. 90-90-90-90 folded in half); at most ``3 ** 8`` completions
    are tried.
    """
    given = np.array(list(angles.values()), dtype=float)
    free = [i for i in range(fold.n) if i not in angles]
    if not is_flat_folded(given) or len(free) > _MAX_FREE:
        return None
    options = [[0.0] + [a for a in (np.pi, -np.pi)
                        if fold.assignment[i] in ('U', 'V' if a > 0 else 'M')] for i in free]
    for values in sorted(product(*options), key=lambda v: np.count_nonzero(v)):
        rho = np.zeros(fold.n)
        rho[list(angles)] = given
        rho[free] = values
        try:
            return flat_folded(fold, rho)
        except ValueError:
            continue
    return None
