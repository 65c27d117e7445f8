"""Starts and goals of a plan as exact states of the fold.

A state is a :class:`~fold_planner.systems.vertex_fold.Deformations` that carries its crease
directions and fold angles, so it stays exact where a construction tree is
super-singular (the flat state of 90-90-90-90, fully folded states) and where a crease at
+-pi needs the side it folded from.
"""

from itertools import product
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner import budget
from fold_planner.errors import (FoldInputError, GoalUnreachableError, PlanningError,
                                 SuperSingularError)
from fold_planner.inputs import shown
from fold_planner.planning.path_checks import state_violation
from fold_planner.planning.targets import FoldAngleGoal, goal_targets, solve_fold_angles
from fold_planner.systems.folded_states import flat_folded, is_flat_folded
from fold_planner.systems.physical_states import physical as physical_mask
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import ANGLE_ROUNDING

#: Most creases left free by a flat-folded goal whose completions are searched.
_MAX_FREE = 8
#: Samples drawn (at most, and IK_SAMPLE_WORK / n: large folds' samples are rarely free of
#: penetration, and each costs O(n^2) to test), and at most how many of the physical ones
#: seed inverse kinematics again when a solution breaks the assignment.
IK_SAMPLES = 256
IK_SAMPLE_WORK = 25_600
IK_SEEDS = 12
#: Batches of samples drawn at most while fewer than IK_SEEDS of them are physical (a
#: strict assignment leaves about 1 physical sample in 150 on 45 deg x 8, so one batch
#: of 256 holds none about one time in six).
IK_ROUNDS = 8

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


def goal_state(fold: SingleVertexFold, goal: Goal, start: Deformations, rng=0,
               physical: bool = True) -> Tuple[Deformations, Optional[float], np.ndarray]:
    """The exact goal state, for fold-angle goals the largest fold-angle error (rad), and
    which creases the goal has fully folded without saying from which side (bool (n,)).

    A FoldAngleGoal naming every crease at 0 or +-pi is a flat-folded state, built in
    closed form (error 0); other fold-angle goals are solved by inverse kinematics in the
    stratum of the start first, and when that fails a goal of creases at 0 or +-pi is
    completed to a flat-folded state (the other creases at 0 or +-pi).  A crease at +-pi
    that the goal does not name (or that a deformation goal gives by its diagonals) may be
    reached from either side.  A fold-angle goal's solution keeps the fold's assignment
    (and does not penetrate when ``physical``): inverse kinematics is seeded again from
    physical samples until one does.
    """
    if not isinstance(goal, FoldAngleGoal):
        state = state_of(fold, goal, 'goal')
        named = np.zeros(fold.n, dtype=bool) if not isinstance(goal, str) \
            else np.ones(fold.n, dtype=bool)
        return state, None, _fully_folded(state) & ~named
    creases, targets = goal_targets(fold, goal)          # validated: refused before any work
    angles = dict(zip(creases.tolist(), targets.tolist()))
    goal = FoldAngleGoal(angles)
    named = np.isin(np.arange(fold.n), creases)
    if np.all(named) and len(angles) == fold.n \
            and is_flat_folded(np.array([angles[i] for i in range(fold.n)], dtype=float)):
        return flat_folded(fold, [angles[i] for i in range(fold.n)]), 0.0, ~named
    try:
        state, residual = _solve(fold, goal, start, rng, physical)
    except (PlanningError, SuperSingularError):
        state, residual = _flat_folded_completion(fold, angles), 0.0
        if state is None:
            raise
    return state, residual, _fully_folded(state) & ~named


def _solve(fold: SingleVertexFold, goal: FoldAngleGoal, start: Deformations, rng,
           physical: bool) -> Tuple[Deformations, float]:
    """Inverse kinematics seeded from the start, then from physical samples whose named
    creases are closest to the targets, until a solution keeps the assignment (and, when
    ``physical``, does not penetrate).

    Raises
    ------
    GoalUnreachableError
        No seed gives a solution that keeps the assignment; the message says what broke.
    """
    angles = goal.fold_angles
    why, unreachable, tried = None, None, 0
    for seed in _seeds(fold, angles, start, rng):
        budget.check()
        tried += 1
        own = np.where(seed.signs == 0, 1, seed.signs).astype(np.int8)
        try:
            beta, signs, residual = solve_fold_angles(fold, goal, seed.diagonals, own, rng)
            state = _with_target_sides(fold.forward(beta, signs), angles)
        except (PlanningError, SuperSingularError) as err:
            unreachable = unreachable or err
            continue
        why = state_violation(fold, state.fold_angles, state.crease_directions, physical)
        if why is None:
            return state, residual
    if why is None:
        raise unreachable
    raise GoalUnreachableError(f'goal: fold angles of creases {shown(list(angles), 4)} are met '
                               f'only by deformations that break the fold\'s rules, as far as '
                               f'{tried} seeds found (the last: {why})')


def _seeds(fold: SingleVertexFold, angles: dict, start: Deformations, rng):
    """The start, then physical samples whose named creases are closest to the targets
    (drawn only when the start's solution is not kept, after the goal was validated), from
    up to ``IK_ROUNDS`` batches until ``IK_SEEDS`` of them are physical."""
    yield start
    rng = np.random.default_rng(rng)                 # one stream for every batch
    creases, target = list(angles), np.array(list(angles.values()), dtype=float)
    size, found = int(np.clip(IK_SAMPLE_WORK // fold.n, IK_SEEDS, IK_SAMPLES)), 0
    for _ in range(IK_ROUNDS):
        budget.check()
        batch = fold.sample(size, rng=rng)
        keep = np.flatnonzero(physical_mask(batch))
        rho = batch.fold_angles[keep][:, creases]
        miss = np.max(np.abs(np.angle(np.exp(1j * (rho - target)))), axis=-1, initial=0.0)
        for k in keep[np.argsort(miss, kind='stable')][:IK_SEEDS - found]:
            found += 1
            yield batch[int(k)]
        if found >= IK_SEEDS:
            return


def _fully_folded(state: Deformations) -> np.ndarray:
    """Which creases of a state are at +-pi (within ANGLE_ROUNDING), bool (n,)."""
    return np.abs(np.abs(state.fold_angles) - np.pi) <= ANGLE_ROUNDING


def _with_target_sides(state: Deformations, angles: dict) -> Deformations:
    """``state`` with the fold angle of every crease the goal puts at +-pi set to the goal's
    sign: at +-pi the crease directions are the same, and the goal says which side it is."""
    rho = state.fold_angles.copy()
    for crease, angle in angles.items():
        if abs(abs(angle) - np.pi) <= ANGLE_ROUNDING and abs(abs(rho[crease]) - np.pi) \
                <= ANGLE_ROUNDING:
            rho[crease] = np.copysign(np.pi, angle)
    return state.fold.configuration(state.crease_directions, rho)


def _flat_folded_completion(fold: SingleVertexFold, angles: dict) -> Optional[Deformations]:
    """A flat-folded state with the given creases at their 0 / +-pi targets and the others
    at 0 or +-pi as the assignment allows (fewest folded first), or None.

    Inverse kinematics cannot reach such states where every construction tree is
    super-singular there (e.g. 90-90-90-90 folded in half); at most ``3 ** 8`` completions
    are tried.
    """
    given = np.array(list(angles.values()), dtype=float)
    free = [i for i in range(fold.n) if i not in angles]
    if not angles or not is_flat_folded(given) or len(free) > _MAX_FREE:
        return None
    options = [[0.0] + [a for a in (np.pi, -np.pi)
                        if fold.assignment[i] in ('U', 'V' if a > 0 else 'M')] for i in free]
    for values in sorted(product(*options), key=lambda v: np.count_nonzero(v)):
        budget.check()
        rho = np.zeros(fold.n)
        rho[list(angles)] = given
        rho[free] = values
        try:
            return flat_folded(fold, rho)
        except ValueError:
            continue
    return None
