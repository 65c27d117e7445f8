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
Then the path goes through intermediate points inside DStretch (a staircase along the
segment pulled towards the Chebyshev centre, see ``_stairs``), taking the longest direct
hop from each point that the exact test allows.
"""

import heapq
from itertools import permutations
from typing import List, Optional

import numpy as np

from fold_planner import budget
from fold_planner.errors import NoPathError
from fold_planner.inputs import shown
from fold_planner.simplex.stretch import DStretch, TOLERANCE
from fold_planner.tolerances import SAME

#: Splits of a segment before the search gives up (0: direct moves only).
MAX_SPLITS = 3
#: Most points of the staircase's straight part through the interior.
MAX_STAIRS = 2000
#: Share of the way from an end to the interior where the staircase's first step ends.
_RAMP_START = 1e-9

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
    direct = _direct(stretch, start, goal)
    if direct is not None or splits == 0:
        return direct
    stairs = _stairs(stretch, start, goal)
    if not stairs:
        return None
    points: List[np.ndarray] = []
    here = 0
    while here < len(stairs) - 1:              # the longest direct hop from here, greedily
        budget.check()
        step = len(stairs) - 1 - here
        hop = _direct(stretch, stairs[here], stairs[here + step])
        while hop is None and step > 1:
            step = (step + 1) // 2 if step > 2 else 1
            hop = _direct(stretch, stairs[here], stairs[here + step])
        if hop is None:
            return None
        points += hop
        here += step
    return points


def _direct(stretch: DStretch, start: np.ndarray, goal: np.ndarray
            ) -> Optional[List[np.ndarray]]:
    """Corners of direct single-diagonal moves from ``start`` to ``goal``, or None."""
    order = _order(stretch, start, goal)
    if order is None:
        return None
    points, here = [], start.copy()
    for j in order:
        here = here.copy()
        here[j] = goal[j]
        points.append(here)
    return points


def _margin(stretch: DStretch, x: np.ndarray) -> float:
    """Radius of the largest ball around ``x`` inside DStretch (0 on its boundary), rad."""
    a, b = stretch.matrix
    norms = np.sqrt(np.asarray(a.multiply(a).sum(axis=1))).ravel()
    return max(0.0, float(np.min((b - a @ x) / np.where(norms > 0, norms, np.inf))))


def _ramp(stretch: DStretch, end: np.ndarray, inner: np.ndarray, radius: float
          ) -> Optional[List[np.ndarray]]:
    """Points from ``end`` towards ``inner`` (which has a ball of radius ``radius``), each
    within the ball of the one before: at distances from ``end`` that grow geometrically,
    from the first step that ``end``'s own margin allows (``_RAMP_START`` on the boundary).
    None when that takes more than ``MAX_STAIRS`` points (a very thin DStretch)."""
    span = float(np.linalg.norm(inner - end))
    if span <= SAME:
        return []
    first = min(1.0, max(_margin(stretch, end) / span, _RAMP_START))
    ratio = radius / span
    count = float(np.ceil(np.log(1 / first) / np.log1p(ratio))) if first < 1 else 0.0
    if count > MAX_STAIRS:
        return None
    t = np.minimum(1.0, first * (1 + ratio) ** np.arange(int(count) + 1))
    return list(end + t[:, None] * (inner - end))


def _stairs(stretch: DStretch, start: np.ndarray, goal: np.ndarray) -> List[np.ndarray]:
    """Points from ``start`` to ``goal`` between which every box lies in DStretch (none
    when a ramp would take more than ``MAX_STAIRS`` points).

    With ``c`` the Chebyshev centre (radius ``R``), the point ``(1 - l) x + l c`` of any
    ``x`` in DStretch carries a ball of radius ``l R`` inside it (convexity).  Along the
    segment pulled halfway to ``c`` points ``R / 2`` apart are therefore close enough for
    the box they span to be inside (any order of moves is valid); from each end to that
    segment, points at geometrically growing distances do the same near the boundary.
    """
    centre, radius = stretch.chebyshev_center
    radius = max(radius, 1e-12)
    pull = 0.5
    inner_a, inner_b = ((1 - pull) * x + pull * centre for x in (start, goal))
    count = int(np.ceil(np.linalg.norm(goal - start) * (1 - pull) / (pull * radius))) + 1
    t = np.linspace(0.0, 1.0, min(count, MAX_STAIRS) + 1)[:, None]
    core = list((1 - t) * inner_a + t * inner_b)
    ramp_a = _ramp(stretch, start, inner_a, pull * radius)
    ramp_b = _ramp(stretch, goal, inner_b, pull * radius)
    if ramp_a is None or ramp_b is None:
        return []
    return [start] + ramp_a + core[1:-1] + ramp_b[::-1] + [goal]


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
    tris = np.arange(len(edges))
    # the kind reads the sides in the tree's order (i, j), (j, k), (i, k)
    back = np.argsort(np.argsort(stretch.tree.triangle_edges, axis=1), axis=1)
    sides = np.take_along_axis(sides, back[:, None, :], axis=-1)
    slack = stretch.kind.slacks(tris, sides.transpose(1, 0, 2))   # (8, n - 2, m)
    valid = np.all(slack >= -TOLERANCE * stretch.slack_scale[:, None], axis=-1).T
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
            f'[{shown(np.degrees(start))}] deg to [{shown(np.degrees(goal))}] deg stays in '
            'DStretch '
            f"({'; '.join(reasons)}){split}; use method linear or auto")
