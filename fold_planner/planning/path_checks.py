"""Independent checks of a planned trajectory before it is returned as valid.

Every point of a trajectory closes the loop by construction (it is placed from a
construction tree).  What the construction does not guarantee is checked here, on the
trajectory's own fold angles and crease directions: the path ends exactly at the goal
(from the side the goal's fold angles say), it is continuous, it keeps the fold's
mountain / valley / flat assignment, no crease passes through +-pi, and no two panels
penetrate each other (DESIGN.md sections 2 and 3).
"""

from typing import Optional

import numpy as np

from fold_planner.patterns.collision import path_collision
from fold_planner.systems.assignment import respects, violations
from fold_planner.tolerances import TOLERANCE

#: Largest step of one crease between consecutive points, in units of the resolution; a
#: larger one is a jump (the chart's limit at a super-singular end is another state).
JUMP_FACTOR = 2.0


def state_violation(fold, fold_angles: np.ndarray, crease_directions: np.ndarray,
                    physical: bool = True) -> Optional[str]:
    """Why one state breaks the assignment or penetrates, or None.

    ``fold_angles`` has shape (n,) (rad), ``crease_directions`` (n, 3).
    """
    found = violations(fold_angles[None], fold.assignment, tol=TOLERANCE)
    if found is not None and (physical or found.kind != 'through_pi'):
        return found.message.replace(' at point 0', '')
    if physical:
        hit = path_collision(crease_directions[None])
        if hit is not None:
            return hit.replace(' at point 0', '')
    return None


def arrival_miss(last: np.ndarray, goal: np.ndarray,
                 free_side: Optional[np.ndarray] = None) -> np.ndarray:
    """How far the last fold angles (n,) are from the goal's, rad; creases in
    ``free_side`` (bool (n,)) are fully folded in the goal from either side."""
    miss = np.abs(last - goal)
    if free_side is not None:
        either = free_side & (np.abs(np.abs(goal) - np.pi) <= TOLERANCE)
        miss = np.where(either, np.minimum(miss, np.abs(last + goal)), miss)
    return miss


def path_violation(fold, trajectory, goal, resolution: float, physical: bool = True,
                   free_side: Optional[np.ndarray] = None) -> Optional[str]:
    """Why a trajectory is not a valid fold path from its start to ``goal``, or None.

    Parameters
    ----------
    fold : SingleVertexFold
        Gives the assignment.
    trajectory : Trajectory
        Positions are unwrapped fold angles (N, n), rad; crease directions (N, n, 3).
    goal : Deformations
        The exact goal state: the last point must have its fold angles to TOLERANCE
        (modulo 2 pi when not ``physical``).
    resolution : float
        Largest planned fold-angle step, rad; steps over ``JUMP_FACTOR`` times it are jumps.
    physical : bool
        Also forbid passing +-pi and penetration (False: a spherical linkage).
    free_side : ndarray of bool, shape (n,), optional
        Creases the goal has fully folded without saying from which side.
    """
    q = trajectory.positions
    miss = arrival_miss(q[-1], goal.fold_angles, free_side)
    if not physical:                      # a linkage may wind around: modulo 2 pi
        miss = np.abs(np.angle(np.exp(1j * (q[-1] - goal.fold_angles))))
    if miss.max() > TOLERANCE:
        k = int(np.argmax(miss))
        return (f'the path reaches crease {k} at {np.degrees(q[-1, k]):+.6g} deg, not at the '
                f'goal\'s {np.degrees(goal.fold_angles[k]):+.6g} deg (it comes from the other '
                'side of the fully folded state)')
    max_step = JUMP_FACTOR * resolution
    if physical:
        found = violations(q, fold.assignment, tol=TOLERANCE, max_step=max_step)
        if found is not None:
            return found.message
        return path_collision(trajectory.crease_directions)
    steps = np.abs(np.diff(q, axis=0))
    if steps.size and steps.max() > max_step:
        point, k = np.unravel_index(int(np.argmax(steps)), steps.shape)
        return f'crease {k} jumps by {np.degrees(steps[point, k]):.4g} deg at point {point + 1}'
    bad = np.flatnonzero(~respects(np.angle(np.exp(1j * q)), fold.assignment, TOLERANCE))
    if bad.size:
        return f'point {bad[0]} breaks the assignment {fold.assignment}'
    return None
