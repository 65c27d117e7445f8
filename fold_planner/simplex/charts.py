"""Charts of DSpace: construction trees in which given deformations are regular.

A construction tree is one chart of DSpace.  Where one of its diagonals is at 0 or pi the
chart is super-singular (DESIGN.md section 3): the two halves of the vertex beside that
diagonal turn freely about it, and ``(beta, s)`` do not determine the deformation.  Other
triangulations of the same polygon are other charts, and a deformation super-singular in
one is often regular in another (the flat state of 60-120-120-60 is super-singular in
``fan:0`` and regular in ``fan:1``).

For a set of deformations this module picks the triangulation whose diagonals stay
farthest from 0 and pi: a max-min (bottleneck) triangulation, by dynamic programming over
the sub-polygons ``i..k`` (O(n^3) numpy work, one vectorised step per sub-polygon size,
O(n^2) memory, for ``n <= MAX_DP``; above that, the best of the fans and of a few
triangulations through a coarse polygon of MAX_DP creases, in O(n^2) time and
O(MAX_DP^2 + n) memory: pair weights are computed on demand, :class:`PairWeights`).
"""

from typing import Callable, List, Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner import budget
from fold_planner.geometry.spherical import central_angle
from fold_planner.simplex import kinematics
from fold_planner.tolerances import REGULAR

#: Largest n for the O(n^3) search over all triangulations; larger folds try the fans.
MAX_DP = 300
#: Coarse polygons (rotations) tried above MAX_DP.
COARSE_OFFSETS = 4
#: Crease pairs whose weights are computed at once (bounds the memory of the fan search).
PAIR_CHUNK = 1 << 16


class PairWeights:
    """Weights of crease pairs ``(i, k)``, computed on demand (O(n) memory per row).

    Parameters
    ----------
    n : int
        Number of creases.
    weigh : callable
        ``(i, k) -> weights`` for index arrays of one shape, rad.
    """

    def __init__(self, n: int, weigh: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> None:
        self.n, self._weigh = n, weigh

    def __call__(self, i: np.ndarray, k: np.ndarray) -> np.ndarray:
        return self._weigh(np.asarray(i), np.asarray(k))

    def rows(self, first: np.ndarray) -> np.ndarray:
        """Weights of the pairs ``(i, k)`` for ``i`` in ``first``, all ``k``: (len, n)."""
        i, k = np.meshgrid(first, np.arange(self.n), indexing='ij')
        return self(i, k)

    def matrix(self) -> np.ndarray:
        """All weights, shape (n, n): for ``n <= MAX_DP`` only."""
        return self.rows(np.arange(self.n))


def pair_margins(points: np.ndarray) -> PairWeights:
    """Distance of every crease pair's central angle from 0 and pi, rad.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Unit crease directions of one deformation.
    """
    def weigh(i, k):
        angle = central_angle(points[i], points[k])
        return np.minimum(angle, np.pi - angle)
    return PairWeights(len(points), weigh)


def inside_margins(a: np.ndarray, b: np.ndarray) -> PairWeights:
    """How far every crease pair stays from 0 and pi inside a straight leg, rad.

    A diagonal moving straight from its value at ``a`` to that at ``b`` (crease
    directions, shape (n, 3) each) is at 0 or pi inside the leg only when it is at the
    same one of them at both ends; the weight is the largest of its margins at the ends
    and half the distance it moves, rad.
    """
    def weigh(i, k):
        angle_a, angle_b = central_angle(a[i], a[k]), central_angle(b[i], b[k])
        return np.maximum.reduce([np.minimum(angle_a, np.pi - angle_a),
                                  np.minimum(angle_b, np.pi - angle_b),
                                  0.5 * np.abs(angle_a - angle_b)])
    return PairWeights(len(a), weigh)


def _least(weights: Sequence[PairWeights]) -> PairWeights:
    """The smallest of several pair weights."""
    return PairWeights(weights[0].n, lambda i, k: np.min([w(i, k) for w in weights], axis=0))


def tree_margin(tree, points: np.ndarray):
    """Smallest distance of the tree's diagonals from 0 and pi at deformations, rad.

    ``points`` has shape (..., n, 3); the result has shape (...) (a float for one
    deformation), infinite for a tree without diagonals (n = 3).
    """
    beta = kinematics.edge_lengths(tree, points)[..., tree.n:]
    margin = np.min(np.minimum(beta, np.pi - beta), axis=-1, initial=np.inf)
    return float(margin) if margin.ndim == 0 else margin


def best_triangulation(weight: np.ndarray, triangle: Optional[Callable] = None
                       ) -> Tuple[float, List[Tuple[int, int, int]]]:
    """The triangulation of the n-gon maximising the smallest weight of its diagonals (and
    of its triangles).

    Parameters
    ----------
    weight : ndarray, shape (n, n)
        Weight of every diagonal ``(i, k)``, ``i < k`` (the upper triangle is read).
    triangle : callable, optional
        ``(i, j, k) -> weights`` of triangles ``i < j < k`` for broadcast index arrays.

    Returns
    -------
    value : float
        The smallest diagonal weight of the result (inf when n = 3).
    triangles : list of (i, j, k)
    """
    n = len(weight)
    w = np.array(weight, dtype=float)
    idx = np.arange(n - 1)
    w[idx, idx + 1] = np.inf                       # polygon sides are no diagonals
    w[0, n - 1] = np.inf
    best = np.full((n, n), -np.inf)
    best[idx, idx + 1] = np.inf
    split = np.zeros((n, n), dtype=int)
    for size in range(2, n):
        i = np.arange(n - size)[:, None]
        k = i + size
        j = i + np.arange(1, size)[None, :]
        value = np.minimum(np.minimum(best[i, j], best[j, k]), np.minimum(w[i, j], w[j, k]))
        if triangle is not None:
            value = np.minimum(value, triangle(i, j, k))
        pick = np.argmax(value, axis=1)
        rows = np.arange(len(i))
        best[i[:, 0], k[:, 0]] = value[rows, pick]
        split[i[:, 0], k[:, 0]] = j[rows, pick]
    triangles, stack = [], [(0, n - 1)]
    while stack:
        i, k = stack.pop()
        j = int(split[i, k])
        triangles.append((i, j, k))
        stack += [(a, b) for a, b in ((i, j), (j, k)) if b - a >= 2]
    return float(best[0, n - 1]), triangles


def _coarse_triangulation(weight: PairWeights, offset: int) -> Tuple[float, List[tuple]]:
    """A max-min triangulation through a coarse polygon: ``MAX_DP`` creases (every
    ``n / MAX_DP``-th from ``offset``) triangulated best, and each pocket between two
    consecutive coarse creases triangulated best on its own (its closing side, a
    diagonal of the fold, counts too).  O(MAX_DP^2 + n) memory, O(MAX_DP^3 + n^3 /
    MAX_DP^2) time; the best over these triangulations, not over all."""
    n = weight.n
    coarse = np.unique((offset + np.arange(MAX_DP) * n // MAX_DP) % n)
    value, tris = best_triangulation(weight(coarse[:, None], coarse[None, :]))
    triangles = [tuple(int(coarse[v]) for v in t) for t in tris]
    ends = np.r_[coarse, coarse[0] + n]
    for first, last in zip(ends[:-1], ends[1:]):
        if last - first < 2:
            continue
        budget.check()
        local = np.arange(first, last + 1) % n
        pocket, tris = best_triangulation(weight(local[:, None], local[None, :]))
        value = min(value, pocket, float(weight(local[0], local[-1])))
        triangles += [tuple(int(local[v]) for v in t) for t in tris]
    return value, triangles


def _best_fan(weight: PairWeights) -> Tuple[float, str]:
    """The fan ``fan:K`` maximising its smallest spoke weight: (value, spec).

    O(n^2) time and O(PAIR_CHUNK) memory: the anchors' rows are weighed in chunks, with
    :func:`fold_planner.budget.check` between them.
    """
    n = weight.n
    value = np.empty(n)
    step = max(1, PAIR_CHUNK // n)
    for first in range(0, n, step):
        budget.check()
        anchors = np.arange(first, min(n, first + step))
        rows = weight.rows(anchors)
        offset = (np.arange(n)[None, :] - anchors[:, None]) % n
        value[anchors] = np.where((offset > 1) & (offset < n - 1), rows, np.inf).min(axis=1)
    k = int(np.argmax(value))
    return float(value[k]), f'fan:{k}'


def chart_for(fold, points: Sequence[np.ndarray],
              weight: Union[None, np.ndarray, PairWeights] = None):
    """A fold over the tree whose diagonals stay farthest from 0 and pi at ``points``.

    Parameters
    ----------
    fold : SingleVertexFold
        Kept as it is when its own tree is regular (``REGULAR``) at every deformation.
    points : sequence of ndarray, shape (n, 3)
        Crease directions of the deformations the chart must describe.
    weight : PairWeights or ndarray of shape (n, n), optional
        Weights of the diagonals to maximise instead of the smallest margin over
        ``points``.

    Returns
    -------
    chart : SingleVertexFold
        ``fold`` itself or ``fold.with_tree(...)``.
    margin : float
        The chart's smallest diagonal weight, rad.

    Notes
    -----
    Up to ``MAX_DP`` creases the best of all triangulations (O(n^2) memory, O(n^3)
    time); above, the best of the fans (O(n) memory, O(n^2) time) and of
    ``COARSE_OFFSETS`` coarse-polygon triangulations (:func:`_coarse_triangulation`).
    """
    own = min(tree_margin(fold.tree, p) for p in points)
    if weight is None and own >= REGULAR:
        return fold, own
    if weight is None:
        weight = _least([pair_margins(p) for p in points])
    elif isinstance(weight, np.ndarray):
        matrix = np.asarray(weight, dtype=float)
        weight = PairWeights(len(matrix), lambda i, k: np.minimum(matrix[i, k], matrix[k, i]))
    if fold.n <= MAX_DP:
        value, triangles = best_triangulation(weight.matrix())
        return fold.with_tree([sorted(t) for t in triangles]), value
    width = -(-fold.n // MAX_DP)
    found = [_best_fan(weight)] + [_coarse_triangulation(weight, k * width // COARSE_OFFSETS)
                                   for k in range(min(width, COARSE_OFFSETS))]
    value, tree = max(found, key=lambda pair: pair[0])
    return fold.with_tree(tree if isinstance(tree, str) else [sorted(t) for t in tree]), value
