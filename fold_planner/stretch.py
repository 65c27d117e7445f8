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
from typing import Optional, Tuple

import numpy as np
import scipy.optimize
import scipy.sparse

from fold_planner.construction_tree import balanced, ConstructionTree
from fold_planner.spherical import third_side_interval, TWO_PI, triangle_slacks
from fold_planner.tolerances import TOLERANCE

# slack = SLACK_SIGNS @ (l1, l2, l3) + SLACK_OFFSET, see triangle_slacks
_SLACK_SIGNS = np.array([[-1, 1, 1], [1, -1, 1], [1, 1, -1], [-1, -1, -1]], dtype=float)
_SLACK_OFFSET = np.array([0.0, 0.0, 0.0, TWO_PI])


def largest_ball(a, b: np.ndarray, max_radius: Optional[float] = None
                 ) -> Tuple[Optional[np.ndarray], float]:
    """Centre and radius of the largest ball in ``{x : a @ x <= b}`` (HiGHS LP).

    ``a`` is dense or scipy.sparse, shape (m, d); the radius is capped at ``max_radius``
    when given.  The centre is None when the LP has no solution.
    """
    norms = np.sqrt(np.asarray(scipy.sparse.csr_matrix(a).multiply(a).sum(axis=1))).ravel()
    a_ub = scipy.sparse.hstack([scipy.sparse.csr_matrix(a),
                                scipy.sparse.csr_matrix(norms[:, None])], format='csr')
    cost = np.zeros(a.shape[1] + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * a.shape[1] + [(None, max_radius)]
    res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=b, bounds=bounds, method='highs')
    if res.status != 0:
        return None, 0.0
    return res.x[:-1], float(res.x[-1])


def nearest_l1(a, b: np.ndarray, point: np.ndarray, cols: np.ndarray,
               values: np.ndarray) -> Optional[np.ndarray]:
    """The point of ``{x : a @ x <= b, x[cols] = values}`` nearest ``point`` in the L1 norm
    (fewest, smallest changes; HiGHS LP), or None when the LP has no solution.

    ``a`` sparse, shape (K, d); ``point`` shape (d,).  Variables ``x`` and ``t >= |x - point|``.
    """
    d = len(point)
    eye = scipy.sparse.identity(d, format='csr')
    a_ub = scipy.sparse.bmat([[a, None], [eye, -eye], [-eye, -eye]], format='csr')
    bounds = np.column_stack([np.full(2 * d, -np.inf), np.full(2 * d, np.inf)])
    bounds[cols] = np.asarray(values, dtype=float)[:, None]
    res = scipy.optimize.linprog(np.r_[np.zeros(d), np.ones(d)], A_ub=a_ub,
                                 b_ub=np.r_[b, point, -point], bounds=bounds, method='highs')
    if res.status != 0 or not np.all(np.isfinite(res.x)):
        return None
    x = res.x[:d]
    x[cols] = values
    return x


def uniform_in(u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Map uniforms ``u`` in ``[0, 1)`` into ``[lo, hi]`` (``lo`` where empty by rounding)."""
    return lo + u * np.maximum(hi - lo, 0.0)


def toward(a, b: np.ndarray, centre: np.ndarray, point: np.ndarray,
           inside: float = 0.0) -> np.ndarray:
    """The point of the segment from ``centre`` to ``point`` where it leaves
    ``{x : a @ x <= b}`` (``point`` itself when inside), ``inside`` of that way back.

    ``a`` dense or sparse, shape (K, d); ``centre`` inside, ``point`` any, shape (d,).
    """
    step = a @ (point - centre)
    room = b - a @ centre
    ahead = step > 0
    lam = float(np.min(room[ahead] / step[ahead], initial=np.inf))
    return centre + (1.0 if lam >= 1.0 else (1.0 - inside) * lam) * (point - centre)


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

    def draw(self, uniforms: np.ndarray) -> np.ndarray:
        """Root-to-leaves draws (the ``fast`` sampler's), shape (count, n - 3), rad.

        ``uniforms`` in ``[0, 1)``, shape (2 (n - 2) + 1, count): the root diagonal, then
        per triangle of each level its two child edges, each uniformly in what its parent
        and the subtrees below leave.  Every draw is in DStretch by construction.
        """
        tree = self.tree
        n = tree.n
        below = self.below
        count = uniforms.shape[1]
        edges = np.empty((len(below), count))           # edge-major: rows gather contiguously
        edges[:n] = self.sector_angles[:, None]
        root = tree.root_edge
        edges[root] = uniform_in(uniforms[0], below[root, 0], below[root, 1])
        row = 1
        for parent, c1, c2, lo1, hi1, lo2, hi2 in self.level_data:
            x = edges[parent]
            u = uniforms[row:row + 2 * len(c1)]
            row += 2 * len(c1)
            # y <= hi1 and z <= hi2 only matter when rounding empties an interval; then they
            # keep a polygon side (lo = hi = alpha) exact
            y_lo = np.maximum(np.maximum(x - hi2, lo2 - x), lo1)
            y_hi = np.minimum(np.minimum(x + hi2, (TWO_PI - lo2) - x), hi1)
            y = np.minimum(uniform_in(u[0::2], y_lo, y_hi), hi1)
            z_lo = np.maximum(np.abs(x - y), lo2)
            z_hi = np.minimum(np.pi - np.abs(np.pi - x - y), hi2)
            edges[c1] = y
            edges[c2] = np.minimum(uniform_in(u[1::2], z_lo, z_hi), hi2)
        return edges[n:].T

    @cached_property
    def balanced(self) -> 'DStretch':
        """DStretch of the same sector angles over a balanced tree (depth ~ log2 n)."""
        return DStretch(self.sector_angles, balanced(self.tree.n))

    @cached_property
    def _outside(self) -> Tuple[np.ndarray, np.ndarray]:
        """Intervals seen from the root side of the tree.

        Returns ``(outside, parent_box)``: per edge id, the values it can take
        given every triangle not below it (shape (2 n - 3, 2)); per triangle,
        the values of its parent edge given every triangle beyond that edge
        (shape (n - 2, 2)), rad.
        """
        tree = self.tree
        outside = np.empty_like(self.below)
        outside[:] = (0.0, np.pi)
        parent_box = self.below[tree.parent_edge].copy()
        if self.dimension == 0:
            return outside, parent_box
        first = tree.levels[0]
        # the root edge seen from one first-level triangle: the other one's subtree
        parent_outside = self.subtree[first[::-1]]
        for depth, level in enumerate(tree.levels):
            if depth > 0:
                parent_outside = outside[tree.parent_edge[level]]
            parent_box[level] = parent_outside
            for own, other in ((0, 1), (1, 0)):
                edge = tree.child_edges[level, own]
                sib = self.below[tree.child_edges[level, other]]
                lo, hi = third_side_interval(parent_outside[:, 0], parent_outside[:, 1],
                                             sib[:, 0], sib[:, 1])
                outside[edge] = np.stack([lo, np.minimum(hi, np.pi)], axis=-1)
        outside[tree.root_edge] = (0.0, np.pi)
        return outside, parent_box

    @cached_property
    def ranges(self) -> np.ndarray:
        """Exact range of every diagonal over DStretch, shape (n - 3, 2), rad."""
        if self.dimension == 0:
            return np.empty((0, 2))
        n = self.tree.n
        outside = self._outside[0][n:]
        below = self.below[n:]
        return np.stack([np.maximum(below[:, 0], outside[:, 0]),
                         np.minimum(below[:, 1], outside[:, 1])], axis=-1)

    @cached_property
    def triangle_boxes(self) -> np.ndarray:
        """Per triangle, the exact joint range of its three sides over DStretch.

        The subtrees beyond a triangle's three edges share no diagonal, so the
        sides vary independently in these intervals, subject only to the
        triangle's own four inequalities.

        Returns
        -------
        ndarray, shape (n - 2, 3, 2)
            ``[lo, hi]`` of the edges ``(i, j), (j, k), (i, k)``, rad.
        """
        tree = self.tree
        boxes = self.below[tree.triangle_edges].copy()
        is_parent = tree.triangle_edges == tree.parent_edge[:, None]
        boxes[is_parent] = self._outside[1]
        return boxes

    @cached_property
    def least_slacks(self) -> np.ndarray:
        """Smallest value of every triangle inequality's slack over DStretch's side boxes.

        Each slack is linear in the sides, so its minimum over
        :attr:`triangle_boxes` is at a corner.  Shape (n - 2, 4), rad.
        """
        lo, hi = self.triangle_boxes[..., 0], self.triangle_boxes[..., 1]
        least = np.where(_SLACK_SIGNS > 0, lo[:, None, :], -hi[:, None, :]).sum(axis=-1)
        return least + _SLACK_OFFSET

    @cached_property
    def flippable(self) -> np.ndarray:
        """Which triangles can be singular somewhere in DStretch, shape (n - 2,), bool.

        A triangle whose orientation sign can never change is not flippable:
        deformations with opposite signs there lie in different components of
        DSpace.  Exact: the triangle's feasible sides are its box of
        :attr:`triangle_boxes` cut by its own inequalities, a convex set that
        meets the singular boundary iff some slack is ``<= 0`` somewhere in the
        box (:attr:`least_slacks`).
        """
        return np.min(self.least_slacks, axis=-1) <= TOLERANCE

    @cached_property
    def slack_system(self) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """``(S, g)`` with the triangle slacks ``== g + S @ beta``.

        ``S`` is sparse, shape ``(4 (n - 2), n - 3)``; row ``4 t + k`` is
        inequality ``k`` of triangle ``t`` in the order of
        :func:`~fold_planner.spherical.triangle_slacks`.
        """
        tree = self.tree
        n, d = tree.n, self.dimension
        m = len(tree.triangles)
        rows = np.repeat(np.arange(4 * m), 3)
        edges = np.tile(tree.triangle_edges, (1, 4)).reshape(m, 4, 3)
        coef = np.broadcast_to(_SLACK_SIGNS, (m, 4, 3))
        is_diag = (edges >= n).ravel()
        side_part = np.where(edges < n, coef * self.sector_angles[np.minimum(edges, n - 1)], 0.0)
        g = (_SLACK_OFFSET + side_part.sum(axis=-1)).ravel()
        s = scipy.sparse.csr_matrix(
            (coef.ravel()[is_diag], (rows[is_diag], edges.ravel()[is_diag] - n)), shape=(4 * m, d))
        return s, g

    @cached_property
    def matrix(self) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """``(A, b)`` with DStretch ``= {beta : A @ beta <= b}``.

        ``A`` is sparse, shape ``(4 (n - 2) + 2 (n - 3), n - 3)`` (rows of
        triangles without a diagonal are left out), ``b`` is a dense vector.
        Rows ``4 t .. 4 t + 3`` are triangle ``t``'s inequalities in the order
        of :func:`~fold_planner.spherical.triangle_slacks`; the last
        ``2 (n - 3)`` rows are ``beta <= pi`` and ``-beta <= 0``.
        """
        s, g = self.slack_system
        d = self.dimension
        keep = np.flatnonzero(np.diff(s.indptr) > 0)
        eye = scipy.sparse.identity(d, format='csr')
        a = scipy.sparse.vstack([-s[keep], eye, -eye], format='csr')
        b = np.concatenate([g[keep], np.full(d, np.pi), np.zeros(d)])
        return a, b

    @cached_property
    def chebyshev_center(self) -> Tuple[np.ndarray, float]:
        """Centre and radius of the largest ball inside DStretch (HiGHS LP), rad.

        Where HiGHS returns no solution (a polytope flat or empty to rounding, a numerical
        status), the tree's middle draw (every interval of :meth:`draw` at its middle) and
        its least distance to a face: a point of DStretch by construction.
        """
        if self.dimension == 0:
            return np.empty(0), 0.0
        a, b = self.matrix
        centre, radius = largest_ball(a, b)
        if centre is not None and np.all(np.isfinite(centre)):
            return centre, radius
        centre = self.draw(np.full((2 * len(self.tree.triangles) + 1, 1), 0.5))[0]
        norms = np.sqrt(np.asarray(a.multiply(a).sum(axis=1))).ravel()
        return centre, max(0.0, float(np.min((b - a @ centre) / norms)))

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

    def retract(self, beta: np.ndarray) -> np.ndarray:
        """Pull a point of shape (n - 3,) into DStretch towards the Chebyshev centre.

        Returns ``beta`` itself when it is inside (to ``TOLERANCE``); otherwise
        the point of the segment from the centre to ``beta`` where it leaves
        DStretch (the least change along that segment).
        """
        if self.contains(beta):
            return beta
        return toward(*self.matrix, self.chebyshev_center[0], beta)
