"""DStretch: the convex set of feasible shape parameters of a construction tree.

The tree triangulates a loop of ``n`` points; its polygon sides are links of fixed value
(sector angles of a vertex, link lengths of a loop) and its ``n - 3`` diagonals are the
shape parameters ``x``, in the unit of the tree's simplex kind
(:mod:`fold_planner.simplex.kinds`).  ``x`` is feasible iff every simplex of the tree can be
formed.  For triangles (spherical, planar, spatial) the conditions are linear, so DStretch
is the polytope ``{x : A @ x <= b}``; for the tetrahedra of Approach One they say that a
Gram matrix affine in ``x`` is positive semidefinite, so DStretch is a spectrahedron.
Both are convex.

Beside the matrix form, the tree structure gives exact intervals: for every
diagonal, the values it can take given only the simplices on the far side of
it from the root (``below``), and its exact range over all of DStretch (the
projection).  Both come from the kind's ``third_side`` (e.g.
:func:`~fold_planner.geometry.spherical.third_side_interval`) applied level by level, with
no optimisation.
"""

from functools import cached_property
from typing import Optional, Tuple

import numpy as np
import scipy.sparse

from fold_planner.simplex.construction_tree import balanced, ConstructionTree
from fold_planner.simplex.kinds import SPHERE
from fold_planner.simplex.polytope import largest_ball, toward, uniform_in
from fold_planner.tolerances import TOLERANCE


class DStretch:
    """The set of feasible shape parameters of a tree for given polygon sides.

    Parameters
    ----------
    sides : ndarray, shape (n,)
        Validated values of the polygon sides (the links), in the kind's unit: sector
        angles of a vertex (rad), link lengths (m), squared link lengths (m^2).
    tree : ConstructionTree
    kind : simplex kind, optional
        One of :mod:`fold_planner.simplex.kinds`; spherical triangles by default.
    limits : ndarray, shape (n - 3, 2), optional
        A range ``[lo, hi]`` per diagonal beyond the kind's own (e.g. the stroke of a
        prismatic joint spanning it), in the kind's unit.

    Attributes
    ----------
    dimension : int
        Number of shape parameters, ``n - 3``.
    below : ndarray, shape (n + n - 3, 2)
        Per edge id, the interval it can take given the simplices below it
        (sides: their value twice; the root diagonal: its exact range).
    is_empty : bool
        True when no shape parameters are feasible (within ``TOLERANCE``, see ``unit``).
    unit : float
        What one unit of tolerance is: 1 for central angles and tetrahedra (whose slacks
        are unitless), the longest side for lengths (m), so that a loop's tolerances are
        relative to its size.
    """

    def __init__(self, sides: np.ndarray, tree: ConstructionTree, kind=SPHERE,
                 limits: Optional[np.ndarray] = None) -> None:
        self.sides = sides
        self.tree = tree
        self.kind = kind.for_tree(tree)
        self.dimension = tree.n - 3
        self.limits = limits
        self.bounds = np.stack(self.kind.bounds(np.arange(2 * tree.n - 3)), axis=-1)
        #: the kind's own bounds, where placement is not determined (limits are not)
        self.kind_bounds = self.bounds[tree.n:].copy()
        self.unit = float(np.max(sides)) if self.kind.unit == 'm' else 1.0
        if limits is not None:
            self.bounds[tree.n:, 0] = np.maximum(self.bounds[tree.n:, 0], limits[:, 0])
            self.bounds[tree.n:, 1] = np.minimum(self.bounds[tree.n:, 1], limits[:, 1])
        self.below, self.subtree = self._below_intervals()
        self.is_empty = bool(np.any(self.below[:, 0] > self.below[:, 1]
                                    + TOLERANCE * self._bound_unit))

    @property
    def sector_angles(self) -> np.ndarray:
        """The polygon sides under their name for a single vertex, shape (n,), rad."""
        return self.sides

    def _below_intervals(self) -> Tuple[np.ndarray, np.ndarray]:
        tree = self.tree
        n = tree.n
        below = self.bounds.copy()
        below[:n] = self.sides[:, None]
        subtree = np.empty((len(tree.triangles), 2))
        for level in reversed(tree.levels):
            c1, c2 = tree.child_edges[level].T
            p = tree.parent_edge[level]
            lo, hi = self.kind.third_side(c1, c2, p, below[c1, 0], below[c1, 1],
                                          below[c2, 0], below[c2, 1])
            subtree[level] = np.stack([lo, hi], axis=-1)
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
        """Root-to-leaves draws (the ``fast`` sampler's), shape (count, n - 3), kind's unit.

        ``uniforms`` in ``[0, 1)``, shape (2 (n - 2) + 1, count): the root diagonal, then
        per triangle of each level its two child edges, each uniformly in what its parent
        and the subtrees below leave.  Every draw is in DStretch by construction.
        """
        tree = self.tree
        n = tree.n
        below = self.below
        count = uniforms.shape[1]
        edges = np.empty((len(below), count))           # edge-major: rows gather contiguously
        edges[:n] = self.sides[:, None]
        root = tree.root_edge
        edges[root] = uniform_in(uniforms[0], below[root, 0], below[root, 1])
        row = 1
        for parent, c1, c2, lo1, hi1, lo2, hi2 in self.level_data:
            u = uniforms[row:row + 2 * len(c1)]
            row += 2 * len(c1)
            edges[c1], edges[c2] = self.kind.children((parent, c1, c2), edges[parent],
                                                      (lo1, hi1, lo2, hi2), u[0::2], u[1::2])
        return edges[n:].T

    @cached_property
    def balanced(self) -> 'DStretch':
        """DStretch of the same sides and kind over a balanced tree (depth ~ log2 n)."""
        if self.limits is not None:        # limits are by diagonal: they need this tree
            return self
        return DStretch(self.sides, balanced(self.tree.n), self.kind)

    @cached_property
    def _outside(self) -> Tuple[np.ndarray, np.ndarray]:
        """Intervals seen from the root side of the tree.

        Returns ``(outside, parent_box)``: per edge id, the values it can take
        given every triangle not below it (shape (2 n - 3, 2)); per triangle,
        the values of its parent edge given every triangle beyond that edge
        (shape (n - 2, 2)), in the kind's unit.
        """
        tree = self.tree
        outside = self.bounds.copy()
        parent_box = self.below[tree.parent_edge].copy()
        if self.dimension == 0:
            return outside, parent_box
        first = tree.levels[0]
        # the root edge seen from one first-level triangle: the other one's subtree
        parent_outside = np.stack([np.maximum(self.subtree[first[::-1], 0],
                                              self.bounds[tree.root_edge, 0]),
                                   np.minimum(self.subtree[first[::-1], 1],
                                              self.bounds[tree.root_edge, 1])], axis=-1)
        for depth, level in enumerate(tree.levels):
            if depth > 0:
                parent_outside = outside[tree.parent_edge[level]]
            parent_box[level] = parent_outside
            for own, other in ((0, 1), (1, 0)):
                edge = tree.child_edges[level, own]
                sib_edge = tree.child_edges[level, other]
                sib = self.below[sib_edge]
                lo, hi = self.kind.third_side(tree.parent_edge[level], sib_edge, edge,
                                              parent_outside[:, 0], parent_outside[:, 1],
                                              sib[:, 0], sib[:, 1])
                outside[edge] = np.stack([np.maximum(lo, self.bounds[edge, 0]),
                                          np.minimum(hi, self.bounds[edge, 1])], axis=-1)
        outside[tree.root_edge] = self.bounds[tree.root_edge]
        return outside, parent_box

    @cached_property
    def ranges(self) -> np.ndarray:
        """Exact range of every diagonal over DStretch, shape (n - 3, 2), kind's unit."""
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
            ``[lo, hi]`` of the edges ``(i, j), (j, k), (i, k)``, kind's unit.
        """
        tree = self.tree
        boxes = self.below[tree.triangle_edges].copy()
        is_parent = tree.triangle_edges == tree.parent_edge[:, None]
        boxes[is_parent] = self._outside[1]
        return boxes

    @cached_property
    def least_slacks(self) -> np.ndarray:
        """Smallest value of every simplex's slacks over DStretch's side boxes
        (:attr:`triangle_boxes`), shape (n - 2, m), by the kind's ``least_slacks``.
        """
        return self.kind.least_slacks(np.arange(len(self.tree.triangles)), self.triangle_boxes)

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
        return np.min(self.least_slacks, axis=-1) <= TOLERANCE * self.slack_scale

    @cached_property
    def slack_system(self) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """``(S, g)`` with the triangle slacks ``== g + S @ x`` (triangle kinds only).

        ``S`` is sparse, shape ``(k (n - 2), n - 3)`` with ``k`` slacks per triangle (4 on
        the sphere, 3 in the plane and in space); row ``k t + q`` is inequality ``q`` of
        triangle ``t`` in the order of the kind's ``slack_signs`` (for the sphere, that of
        :func:`~fold_planner.geometry.spherical.triangle_slacks`).
        """
        tree = self.tree
        n, d = tree.n, self.dimension
        m = len(tree.triangles)
        signs, offset = self._linear_kind().slack_signs, self.kind.slack_offset
        k = len(offset)
        rows = np.repeat(np.arange(k * m), 3)
        edges = np.tile(tree.triangle_edges, (1, k)).reshape(m, k, 3)
        coef = np.broadcast_to(signs, (m, k, 3))
        is_diag = (edges >= n).ravel()
        side_part = np.where(edges < n, coef * self.sides[np.minimum(edges, n - 1)], 0.0)
        g = (offset + side_part.sum(axis=-1)).ravel()
        s = scipy.sparse.csr_matrix(
            (coef.ravel()[is_diag], (rows[is_diag], edges.ravel()[is_diag] - n)), shape=(k * m, d))
        return s, g

    def with_margin(self, margin: float) -> np.ndarray:
        """``b`` of :attr:`matrix` with every diagonal kept ``margin`` (times :attr:`unit`)
        away from the kind's own bounds, where placement is not determined (0 and ``pi`` on
        the sphere, 0 for lengths); limits are kept as they are."""
        _, b = self.matrix
        lo, hi = self.bounds[self.tree.n:].T
        kind_lo, kind_hi = self.kind_bounds.T
        capped = np.isfinite(hi)
        step = margin * self.unit
        tight_hi = np.minimum(hi, kind_hi - step)[capped]
        tight_lo = np.maximum(lo, kind_lo + step)
        return np.concatenate([b[:len(b) - len(tight_hi) - len(tight_lo)], tight_hi, -tight_lo])

    @property
    def slack_rows(self) -> int:
        """Slacks per simplex: rows ``k t .. k t + k - 1`` of :attr:`slack_system` are
        simplex ``t``'s."""
        return len(self.kind.slack_offset)

    def _linear_kind(self):
        if not self.kind.linear:
            raise TypeError(f'DStretch of {self.kind.name} is not a polytope: no matrix form')
        return self.kind

    @cached_property
    def matrix(self) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """``(A, b)`` with DStretch ``= {x : A @ x <= b}`` (triangle kinds only).

        ``A`` is sparse, ``b`` a dense vector.  The first rows are the triangles'
        inequalities of :attr:`slack_system` (rows without a diagonal left out); then
        ``x <= hi`` for the diagonals with a finite upper bound (``pi`` on the sphere, a
        limit); the last ``n - 3`` rows are ``-x <= -lo`` (``lo`` = 0 without limits).
        """
        s, g = self.slack_system
        d = self.dimension
        keep = np.flatnonzero(np.diff(s.indptr) > 0)
        lo, hi = self.bounds[self.tree.n:].T
        capped = np.flatnonzero(np.isfinite(hi))
        eye = scipy.sparse.identity(d, format='csr')
        a = scipy.sparse.vstack([-s[keep], eye[capped], -eye], format='csr')
        b = np.concatenate([g[keep], hi[capped], -lo])
        return a, b

    @cached_property
    def chebyshev_center(self) -> Tuple[np.ndarray, float]:
        """An interior point of DStretch and its margin, in the kind's unit.

        For triangle kinds: the centre and radius of the largest ball inside the polytope
        (HiGHS LP).  Where HiGHS returns no solution (a polytope flat or empty to
        rounding, a numerical status), and for tetrahedra: the tree's middle draw (every
        interval of :meth:`draw` at its middle), a point of DStretch by construction, with
        its least distance to a face (triangles) or its least slack (tetrahedra, a
        principal minor of the normalised Gram matrix, unitless).
        """
        if self.dimension == 0:
            return np.empty(0), 0.0
        if self.kind.linear:
            a, b = self.matrix
            centre, radius = largest_ball(a, b)
            if centre is not None and np.all(np.isfinite(centre)):
                return centre, radius
        centre = self.draw(np.full((2 * len(self.tree.triangles) + 1, 1), 0.5))[0]
        if not self.kind.linear:
            return centre, max(0.0, float(np.min(self.scaled_slacks(centre))))
        norms = np.sqrt(np.asarray(a.multiply(a).sum(axis=1))).ravel()
        return centre, max(0.0, float(np.min((b - a @ centre) / norms)))

    def lengths(self, beta: np.ndarray) -> np.ndarray:
        """All edge values, shape (..., 2 n - 3): the sides then ``beta``."""
        beta = np.asarray(beta, dtype=float)
        sides = np.broadcast_to(self.sides, beta.shape[:-1] + (self.tree.n,))
        return np.concatenate([sides, beta], axis=-1)

    def slacks(self, beta: np.ndarray) -> np.ndarray:
        """Slacks of every simplex, shape (..., n - 2, m), in the kind's unit: the triangle
        inequalities (``m`` = 4 on the sphere, 3 otherwise; see the kinds'
        ``slack_signs``), or the four principal minors of a tetrahedron's normalised Gram
        matrix (unitless, :meth:`ConeTetrahedra.slacks`)."""
        lengths = self.lengths(beta)[..., self.tree.triangle_edges]
        return self.kind.slacks(np.arange(len(self.tree.triangles)), lengths)

    def scaled_slacks(self, beta: np.ndarray) -> np.ndarray:
        """:meth:`slacks` divided by :attr:`slack_scale`, so that one tolerance serves every
        kind and size; shape (..., n - 2, m)."""
        slacks = self.slacks(beta)
        return slacks if self._unit_slacks else slacks / self.slack_scale[:, None]

    @cached_property
    def _unit_slacks(self) -> bool:
        return bool(np.all(self.slack_scale == 1.0))

    @cached_property
    def slack_scale(self) -> np.ndarray:
        """What a unit of tolerance is in each simplex's slacks, shape (n - 2,): ``unit`` for
        triangles, 1 for tetrahedra (unitless slacks and ``least_slacks`` in rad)."""
        scale = self.kind.scale(np.arange(len(self.tree.triangles)))
        return scale * self.unit if self.kind.linear else scale

    @property
    def _bound_unit(self) -> float:
        """A unit of tolerance of the edge values themselves (m^2 for tetrahedra)."""
        return float(np.max(self.sides)) if self.kind.unit == 'm^2' else self.unit

    def contains(self, beta: np.ndarray, tol: float = TOLERANCE) -> np.ndarray:
        """Whether ``beta`` (shape (..., n - 3)) is in DStretch up to ``tol`` times
        :attr:`slack_scale` (rad, a share of the longest side, unitless for tetrahedra);
        shape (...)."""
        beta = np.asarray(beta, dtype=float)
        inside = np.all(self.scaled_slacks(beta) >= -tol, axis=(-2, -1))
        lo, hi = self.bounds[self.tree.n:].T
        room = tol * self._bound_unit
        return inside & np.all((beta >= lo - room) & (beta <= hi + room), axis=-1)

    def singular(self, beta: np.ndarray, tol: float = TOLERANCE) -> np.ndarray:
        """Which simplices are singular (flat) at ``beta`` (slacks within ``tol`` times
        :attr:`slack_scale` of 0): shape (..., n - 2), bool."""
        return np.min(self.scaled_slacks(beta), axis=-1) <= tol

    def retract(self, beta: np.ndarray) -> np.ndarray:
        """Pull a point of shape (n - 3,) into DStretch towards the Chebyshev centre.

        Returns ``beta`` itself when it is inside (to ``TOLERANCE``); otherwise
        the point of the segment from the centre to ``beta`` where it leaves
        DStretch (the least change along that segment).
        """
        if self.contains(beta):
            return beta
        return toward(*self.matrix, self.chebyshev_center[0], beta)   # triangle kinds
