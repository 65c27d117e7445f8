"""Manhattan paths: move one diagonal at a time and stay inside DStretch.

A move sets one shape parameter to its goal value.  DStretch is convex, so a
move stays inside iff its end does; whether an order of moves works therefore
depends only on the corners visited, and the order matters.  The search is a
depth-first walk over the sets of diagonals already moved (lowest index
first), remembering dead sets.  When no order of direct moves exists, the
segment is split at a point pulled towards the Chebyshev centre and each half
is tried again, which gives a short sequence with more moves.
"""

from typing import List, Optional, Set

import numpy as np

from fold_planner.errors import NoPathError
from fold_planner.stretch import DStretch

#: Shape parameters closer than this are equal, rad.
SAME = 1e-12
#: Splits of a segment before the search gives up.
MAX_SPLITS = 3
#: Sets of moved diagonals the search may visit per segment, per diagonal to move.
VISITS_PER_MOVE = 4


def moves(stretch: DStretch, start: np.ndarray, goal: np.ndarray,
          splits: int = MAX_SPLITS) -> List[np.ndarray]:
    """Corners of a Manhattan path from ``start`` to ``goal``, both in DStretch.

    Parameters
    ----------
    start, goal : ndarray, shape (n - 3,)
        Shape parameters, rad.

    Returns
    -------
    list of ndarray, shape (n - 3,)
        The points after each move, ending with ``goal``; consecutive points
        differ in exactly one coordinate.

    Raises
    ------
    NoPathError
        No order of single-diagonal moves stays inside DStretch, even after
        splitting; the message names the move that fails and why.
    """
    order = _order(stretch, start, goal)
    if order is not None:
        points, here = [], start.copy()
        for j in order:
            here = here.copy()
            here[j] = goal[j]
            points.append(here)
        return points
    if splits == 0:
        raise NoPathError(_why(stretch, start, goal))
    mid = 0.5 * (start + goal)
    mid = mid + 0.5 * (stretch.chebyshev_center[0] - mid)
    return moves(stretch, start, mid, splits - 1) + moves(stretch, mid, goal, splits - 1)


def _order(stretch: DStretch, start: np.ndarray, goal: np.ndarray) -> Optional[List[int]]:
    """An order of the differing coordinates whose corners all lie in DStretch, or None."""
    todo = tuple(int(j) for j in np.flatnonzero(np.abs(goal - start) > SAME))
    dead: Set[frozenset] = set()
    visits = [0]

    def walk(here: np.ndarray, left: tuple) -> Optional[List[int]]:
        if not left:
            return []
        key = frozenset(left)
        if key in dead or visits[0] >= VISITS_PER_MOVE * len(todo) + 16:
            return None
        visits[0] += 1
        corners = np.repeat(here[None], len(left), axis=0)
        corners[np.arange(len(left)), left] = goal[list(left)]
        for k in np.flatnonzero(stretch.contains(corners)):
            rest = walk(corners[k], left[:k] + left[k + 1:])
            if rest is not None:
                return [left[k]] + rest
        dead.add(key)
        return None

    return walk(start.astype(float), todo)


def _why(stretch: DStretch, start: np.ndarray, goal: np.ndarray) -> str:
    """Message: why no single-diagonal move can start from ``start`` towards ``goal``."""
    tree = stretch.tree
    reasons = []
    for j in np.flatnonzero(np.abs(goal - start) > SAME):
        corner = start.copy()
        corner[j] = goal[j]
        slack = stretch.slacks(corner).min(axis=-1)
        t = int(np.argmin(slack))
        if slack[t] < 0:
            reasons.append(f'moving diagonal {j} {tree.diagonals[j].tolist()} first to '
                           f'{np.degrees(goal[j]):.6g} deg breaks triangle {t} '
                           f'{tree.triangles[t].tolist()} by {-slack[t]:.3g} rad')
    detail = '; '.join(reasons[:3]) or 'every order reaches a corner outside it later'
    return ('no Manhattan path: no order of single-diagonal moves from '
            f'{np.round(np.degrees(start), 6).tolist()} deg to '
            f'{np.round(np.degrees(goal), 6).tolist()} deg stays in DStretch ({detail}); '
            'use method linear or auto')
