"""DStretch: the convex polytope of feasible shape parameters of a construction tree.

``beta`` (the central angles of the tree's diagonals) is feasible iff every
triangle of the tree, with sides taken from the sector angles ``alpha`` and
from ``beta``, satisfies the four spherical triangle inequalities, and
``0 <= beta <= pi``.  All of them are linear, so DStretch is
``{beta : A @ beta <= b}``.

Beside the matrix form, the tree structure gives exact intervals: for every
diagonal, the values it can take given only the triangles on the far side of
it from the root (``below``), and its exact range over all of DStretch (the
projection).  Both come from :func:`~fold_planner.spherical.third_side_interval`
applied level by level, with no optimisation.
"""

from functools import cached_property
from typing import Tuple

import numpy as np
import scipy.optimize
import scipy.sparse

from fold_planner.construction_tree import balanced, ConstructionTree
from fold_planner.spherical import third_side_interval, TWO_PI, triangle_slacks

#: Default tolerance of feasibility and singularity tests, rad.
TOLERANCE = 1e-9

# slack = SLACK_SIGNS @ (l1, l2, l3) + SLACK_OFFSET, see triangle_slacks
_SLACK_SIGNS = np.array([[-1, 1, 1], [1, -1, 1], [1, 1, -1], [-1, -1, -1]], dtype=float)
_SLACK_OFFSET = np.array([0.0, 0.0, 0.0, TWO_PI])


class DStretch:
    """The set of feasible shape parameters of a tree for given sector angles.

    Parameters
    ----------
    sector_angles : ndarray, shape (n,)
        Validated sector angles, rad.
    tree : ConstructionTree

    Attributes
    ----------
    dimension : int
        Number of shape parameters, ``n - 3``.
    below : ndarray, shape (n + n - 3, 2)
        Per edge id, the interval it can take given the triangles below it
        (sides: the sector angle twice; the root diagonal: its exact range).
    is_empty : bool
        True when no shape parameters are feasible (within ``TOLERANCE``).
    """

    def __init__(self, sector_angles: np.ndarray, tree: ConstructionTree) -> None:
        self.sector_angles = sector_angles
        self.tree = tree
        self.dimension = tree.n - 3
        self.below, self.subtree = self._below_intervals()
        self.is_empty = bool(np.any(self.below[:, 0] > self.below[:, 1] + TOLERANCE))

    def _below_intervals(self) -> Tuple[np.ndarray, np.ndarray]:
        tree = self.tree
        n = tree.n
        below = np.empty((n + self.dimension, 2))
        below[:n] = self.sector_angles[:, None]
        below[n:] = (0.0, np.pi)
        subtree = np.empty((len(tree.triangles), 2))
        for level in reversed(tree.levels):
            c1, c2 = tree.child_edges[level].T
            lo, hi = third_side_interval(below[c1, 0], below[c1, 1], below[c2, 0], below[c2, 1])
            subtree[level] = np.stack([lo, hi], axis=-1)
            p = tree.parent_edge[level]
            np.maximum.at(below[:, 0], p, lo)
            np.minimum.at(below[:, 1], p, hi)
        return below, subtree

    @cached_property
    def level_data(self) -> Tuple[Tuple[np.ndarray, ...], ...]:
        """Per tree level: parent and child edge ids and the children's ``below`` bounds.

        Each entry is ``(parent, c1, c2, lo1, hi1, lo2, hi2)``; ids have shape
        ``(w,)``, bounds shape ``(w, 1)`` to broadcast over a batch.
        """
        tree = self.tree
        data = []
        for level in tree.levels:
            c1, c2 = tree.child_edges[level].T
            bounds = (self.below[c, k][:, None] for c in (c1, c2) for k in (0, 1))
            data.append((tree.parent_edge[level], c1, c2, *bounds))
        return tuple(data)

    @cached_property
    def balanced(self) -> 'DStretch':
        """DStretch of the same sector angles over a balanced tree (depth ~ log2 n)."""
        return DStretch(self.sector_angles, balanced(self.tree.n))

    @cached_property
    def ranges(self) -> np.ndarray:
        """Exact range of every diagonal over DStretch, shape (n - 3, 2), rad."""
        tree = self.tree
        n = tree.n
        outside = np.empty_like(self.below)
        outside[:] = (0.0, np.pi)
        if self.dimension == 0:
            return np.empty((0, 2))
        first = tree.levels[0]
        # the root edge seen from one first-level triangle: the other one's subtree
        parent_outside = self.subtree[first[::-1]]
        for depth, level in enumerate(tree.levels):
            if depth > 0:
                parent_outside = outside[tree.parent_edge[level]]
            for own, other in ((0, 1), (1, 0)):
                edge = tree.child_edges[level, own]
                sib = self.below[tree.child_edges[level, other]]
                lo, hi = third_side_interval(parent_outside[:, 0], parent_outside[:, 1],
                                             sib[:, 0], sib[:, 1])
                outside[edge] = np.stack([lo, np.minimum(hi, np.pi)], axis=-1)
        outside[tree.root_edge] = (0.0, np.pi)
        below = self.below[n:]
        return np.stack([np.maximum(below[:, 0], outside[n:, 0]),
                         np.minimum(below[:, 1], outside[n:, 1])], axis=-1)

    @cached_property
    def matrix(self) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """``(A, b)`` with DStretch ``= {beta : A @ beta <= b}``.

        ``A`` is sparse, shape ``(4 (n - 2) + 2 (n - 3), n - 3)`` (rows of
        triangles without a diagonal are left out), ``b`` is a dense vector.
        Rows ``4 t .. 4 t + 3`` are triangle ``t``'s inequalities in the order
        of :func:`~fold_planner.spherical.triangle_slacks`; the last
        ``2 (n - 3)`` rows are ``beta <= pi`` and ``-beta <= 0``.
        """
        tree = self.tree
        n, d = tree.n, self.dimension
        m = len(tree.triangles)
        rows = np.repeat(np.arange(4 * m), 3)
        edges = np.tile(tree.triangle_edges, (1, 4)).reshape(m, 4, 3)
        coef = -np.broadcast_to(_SLACK_SIGNS, (m, 4, 3))
        is_diag = (edges >= n).ravel()
        side_part = np.where(edges < n, coef * self.sector_angles[np.minimum(edges, n - 1)], 0.0)
        b_tri = (_SLACK_OFFSET - side_part.sum(axis=-1)).ravel()
        a_tri = scipy.sparse.csr_matrix(
            (coef.ravel()[is_diag], (rows[is_diag], edges.ravel()[is_diag] - n)), shape=(4 * m, d))
        keep = np.flatnonzero(np.diff(a_tri.indptr) > 0)
        eye = scipy.sparse.identity(d, format='csr')
        a = scipy.sparse.vstack([a_tri[keep], eye, -eye], format='csr')
        b = np.concatenate([b_tri[keep], np.full(d, np.pi), np.zeros(d)])
        return a, b

    @cached_property
    def chebyshev_center(self) -> Tuple[np.ndarray, float]:
        """Centre and radius of the largest ball inside DStretch (HiGHS LP), rad."""
        a, b = self.matrix
        if self.dimension == 0:
            return np.empty(0), 0.0
        norms = np.sqrt(np.asarray(a.multiply(a).sum(axis=1))).ravel()
        a_ub = scipy.sparse.hstack([a, scipy.sparse.csr_matrix(norms[:, None])], format='csr')
        cost = np.zeros(self.dimension + 1)
        cost[-1] = -1.0
        res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=b, bounds=(None, None),
                                     method='highs')
        return res.x[:-1], float(res.x[-1])

    def lengths(self, beta: np.ndarray) -> np.ndarray:
        """All edge lengths, shape (..., 2 n - 3): sector angles then ``beta``."""
        beta = np.asarray(beta, dtype=float)
        sides = np.broadcast_to(self.sector_angles, beta.shape[:-1] + (self.tree.n,))
        return np.concatenate([sides, beta], axis=-1)

    def slacks(self, beta: np.ndarray) -> np.ndarray:
        """Triangle inequality slacks, shape (..., n - 2, 4), rad (see ``triangle_slacks``)."""
        lengths = self.lengths(beta)[..., self.tree.triangle_edges]
        return triangle_slacks(lengths[..., 0], lengths[..., 1], lengths[..., 2])

    def contains(self, beta: np.ndarray, tol: float = TOLERANCE) -> np.ndarray:
        """Whether ``beta`` (shape (..., n - 3)) is in DStretch up to ``tol`` rad; shape (...)."""
        beta = np.asarray(beta, dtype=float)
        inside = np.all(self.slacks(beta) >= -tol, axis=(-2, -1))
        return inside & np.all((beta >= -tol) & (beta <= np.pi + tol), axis=-1)

    def singular(self, beta: np.ndarray, tol: float = TOLERANCE) -> np.ndarray:
        """Which triangles are singular at ``beta``: shape (..., n - 2), bool."""
        return np.min(self.slacks(beta), axis=-1) <= tol
