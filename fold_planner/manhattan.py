"""Manhattan paths: move one diagonal at a time and stay inside DStretch.

A move sets one shape parameter to its goal value.  DStretch is convex, so a
move stays inside iff its end does, and the order of the moves matters.  The
question decomposes by triangle: at every corner, a triangle's shape depends
only on which of its (at most three) diagonals have moved, so an order is valid
iff, for every triangle, the order it induces on its own diagonals keeps that
triangle valid.  Each triangle has at most six such local orders, all checked
at once.  Two triangles share at most one diagonal and the triangles form a
tree, so local orders chosen independently never conflict; a topological sort
of their union (lowest index first) is a valid global order.  The test is exact:
when some triangle has no valid local order, no order of direct moves exists.
Then the segment is split at a point pulled towards the Chebyshev centre and
each half is tried again, which gives a short sequence with more moves.
"""

import heapq
from itertools import permutations
from typing import List, Optional

import numpy as np

from fold_planner.errors import NoPathError
from fold_planner.spherical import triangle_slacks
from fold_planner.stretch import DStretch, TOLERANCE

#: Shape parameters closer than this are equal, rad.
SAME = 1e-12
#: Splits of a segment before the search gives up.
MAX_SPLITS = 3

_ORDERS = np.array(list(permutations(range(3))))                # (6, 3) edge positions
#: Edge subsets (bit masks) moved after the first and the second move of each order.
_PREFIXES = np.stack([1 << _ORDERS[:, 0], (1 << _ORDERS[:, 0]) | (1 << _ORDERS[:, 1])], axis=1)
_SUBSETS = ((np.arange(8)[:, None] >> np.arange(3)) & 1).astype(bool)   # (8, 3)


def moves(stretch: DStretch, start: np.ndarray, goal: np.ndarray,
          splits: int = MAX_SPLITS) -> List[np.ndarray]:
    """Corners of a Manhattan path from ``start`` to ``goal``, both in DStretch.

    Parameters
    ----------
    start, goal : ndarray, shape (n - 3,)
        Shape parameters, rad.
    splits : int
        How many times a segment without a direct order may be split.

    Returns
    -------
    list of ndarray, shape (n - 3,)
        The points after each move, ending with ``goal``; consecutive points
        differ in exactly one coordinate.

    Raises
    ------
    NoPathError
        No order of single-diagonal moves stays inside DStretch, even after
        splitting; the message names the triangles that block it.
    """
    points = _split_moves(stretch, start, goal, splits)
    if points is None:
        raise NoPathError(_why(stretch, start, goal, splits))
    return points


def _split_moves(stretch: DStretch, start: np.ndarray, goal: np.ndarray,
                 splits: int) -> Optional[List[np.ndarray]]:
    order = _order(stretch, start, goal)
    if order is not None:
        points, here = [], start.copy()
        for j in order:
            here = here.copy()
            here[j] = goal[j]
            points.append(here)
        return points
    if splits == 0:
        return None
    mid = 0.5 * (start + goal)
    mid = mid + 0.5 * (stretch.chebyshev_center[0] - mid)
    first = _split_moves(stretch, start, mid, splits - 1)
    second = _split_moves(stretch, mid, goal, splits - 1) if first is not None else None
    return None if second is None else first + second


def _edges(stretch: DStretch) -> np.ndarray:
    """Edge indices of every triangle (into ``lengths``), ascending, shape (n - 2, 3)."""
    return np.sort(stretch.tree.triangle_edges, axis=1)


def local_orders(stretch: DStretch, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Which orders of its three edges keep each triangle valid, shape (n - 2, 6), bool.

    Order ``k`` moves the triangle's edges (ascending edge index, see ``_edges``) in
    the order ``permutations(range(3))[k]``; edges that do not change (sector angles,
    diagonals already at the goal) make several orders equivalent.
    """
    edges = _edges(stretch)
    before = stretch.lengths(start)[edges]                         # (n - 2, 3)
    after = stretch.lengths(goal)[edges]
    sides = np.where(_SUBSETS[None], after[:, None], before[:, None])     # (n - 2, 8, 3)
    slack = triangle_slacks(sides[..., 0], sides[..., 1], sides[..., 2])
    valid = np.all(slack >= -TOLERANCE, axis=-1)                   # (n - 2, 8)
    return valid[:, _PREFIXES[:, 0]] & valid[:, _PREFIXES[:, 1]]


def _order(stretch: DStretch, start: np.ndarray, goal: np.ndarray) -> Optional[List[int]]:
    """A valid order of the differing diagonals, or None when none exists."""
    ok = local_orders(stretch, start, goal)
    if not np.all(np.any(ok, axis=1)):
        return None
    n = stretch.tree.n
    diagonal = _edges(stretch) - n                                  # < 0: a sector angle
    moving = np.abs(goal - start) > SAME
    chosen = diagonal[np.arange(len(ok))[:, None], _ORDERS[np.argmax(ok, axis=1)]]
    after: List[List[int]] = [[] for _ in range(n - 3)]
    indegree = np.zeros(n - 3, dtype=int)
    for row in chosen:                                              # n - 2 triangles
        seq = [int(d) for d in row if d >= 0 and moving[d]]
        for a, b in zip(seq, seq[1:]):
            after[a].append(b)
            indegree[b] += 1
    ready = [int(j) for j in np.flatnonzero(moving & (indegree == 0))]
    heapq.heapify(ready)
    order = []
    while ready:
        j = heapq.heappop(ready)
        order.append(j)
        for b in after[j]:
            indegree[b] -= 1
            if indegree[b] == 0:
                heapq.heappush(ready, b)
    return order


def _why(stretch: DStretch, start: np.ndarray, goal: np.ndarray, splits: int) -> str:
    """Message: which triangles no order of direct single-diagonal moves keeps valid."""
    tree = stretch.tree
    blocked = np.flatnonzero(~np.any(local_orders(stretch, start, goal), axis=1))
    moving = np.abs(goal - start) > SAME
    diagonal = _edges(stretch) - tree.n
    reasons = []
    for t in blocked[:3]:
        own = [int(d) for d in diagonal[t] if d >= 0 and moving[d]]
        reasons.append(f'triangle {t} {tree.triangles[t].tolist()} breaks in every order '
                       f'of moving its diagonals {own}')
    split = f', nor after splitting the segment {splits} times' if splits else ''
    return ('no Manhattan path: no order of single-diagonal moves from '
            f'{np.round(np.degrees(start), 6).tolist()} deg to '
            f'{np.round(np.degrees(goal), 6).tolist()} deg stays in DStretch '
            f"({'; '.join(reasons)}){split}; use method linear or auto")
