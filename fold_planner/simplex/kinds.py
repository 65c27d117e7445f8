"""Simplex kinds of the construction-tree engine (the paper's Section II, Theorem 1).

A construction tree here triangulates a loop of ``n`` points ``0..n-1`` (a polygon, see
:mod:`fold_planner.simplex.construction_tree`); each tree triangle ``(i, j, k)`` stands for
one simplex of a kind:

``SPHERE``
    spherical triangle on the unit sphere; edges are central angles (rad) in
    ``[0, pi]``; an orientation sign per triangle (a single-vertex fold, Approach Two).
``PLANE``
    Euclidean triangle in R^2; edges are lengths (m); a sign per triangle (a planar loop
    with revolute joints).
``SPACE``
    Euclidean triangle in R^3; edges are lengths (m); adjacent triangles turn freely
    about their shared edge, so the orientation data are a dihedral angle per tree
    diagonal (a spatial loop with spherical joints).
:class:`ConeTetrahedra`
    the tetrahedron ``(O, i, j, k)`` with a common apex ``O`` at fixed distances
    ``r[i]`` from the points; edges are squared lengths (m^2); a sign per tetrahedron
    (a single-vertex fold, Approach One).

A kind answers, for one triangle of edges ``(e1, e2, e3)`` (edge ids of the tree), the
questions the engine asks: the exact range of a third edge when the other two vary in
intervals (the projection that makes sampling and ranges exact), the slacks of the
formability conditions, the bounds of a free edge, and the placement of the third point
(:mod:`fold_planner.simplex.placement`).  Every range is an interval because DStretch is
convex in the kind's edge parameter: linear inequalities for triangles, a 3x3 Gram matrix
positive semidefinite (affine in squared lengths) for tetrahedra (DESIGN.md section 3).
"""

from dataclasses import dataclass
from typing import Tuple

import numpy as np

from fold_planner.geometry import euclidean, spherical
from fold_planner.simplex.polytope import uniform_in

Interval = Tuple[np.ndarray, np.ndarray]


@dataclass(frozen=True)
class TriangleKind:
    """A kind whose formability conditions are linear in its edge parameter.

    Attributes
    ----------
    name : str
        ``'sphere'``, ``'plane'`` or ``'space'``.
    unit : str
        Unit of the edge parameter: ``'rad'`` or ``'m'``.
    top : float
        Largest value of any edge (``pi`` for central angles, ``inf`` for lengths).
    orientation : str
        ``'sign'`` (one per triangle) or ``'dihedral'`` (one per diagonal).
    dim : int
        Coordinates of a placed point.
    slack_signs, slack_offset : ndarray, shapes (m, 3) and (m,)
        Slacks ``= slack_signs @ (l1, l2, l3) + slack_offset``, all ``>= 0`` iff the sides
        ``(l1, l2, l3)`` form the triangle.
    """

    name: str
    unit: str
    top: float
    orientation: str
    dim: int
    slack_signs: np.ndarray
    slack_offset: np.ndarray
    linear = True

    def for_tree(self, tree) -> 'TriangleKind':
        """The kind as used on ``tree`` (triangle kinds need nothing of the tree)."""
        return self

    def bounds(self, edges: np.ndarray) -> Interval:
        """Range of free edges ``edges`` (ids, shape (e,)) before any triangle: ``[0, top]``."""
        return np.zeros(len(edges)), np.full(len(edges), self.top)

    def third_side(self, e1, e2, e3, lo1, hi1, lo2, hi2) -> Interval:
        """Exact range of edge ``e3`` of a triangle whose edges ``e1``, ``e2`` vary in
        ``[lo1, hi1]`` and ``[lo2, hi2]`` (ids unused by triangle kinds)."""
        geometry = spherical if self.name == 'sphere' else euclidean
        return geometry.third_side_interval(lo1, hi1, lo2, hi2)

    def children(self, edges, x: np.ndarray, boxes, u1: np.ndarray, u2: np.ndarray):
        """The root-to-leaves draw of a level's two child edges (see :func:`children`), in
        the closed forms of the triangle inequalities given the parent edge ``x``."""
        lo1, hi1, lo2, hi2 = boxes
        if self.name == 'sphere':
            y_lo = np.maximum(np.maximum(x - hi2, lo2 - x), lo1)
            y_hi = np.minimum(np.minimum(x + hi2, (spherical.TWO_PI - lo2) - x), hi1)
        else:
            y_lo = np.maximum(np.maximum(x - hi2, lo2 - x), lo1)
            y_hi = np.minimum(x + hi2, hi1)
        y = np.minimum(uniform_in(u1, y_lo, y_hi), hi1)
        z_lo = np.maximum(np.abs(x - y), lo2)
        z_hi = x + y if self.name != 'sphere' else np.pi - np.abs(np.pi - x - y)
        return y, np.minimum(uniform_in(u2, z_lo, np.minimum(z_hi, hi2)), hi2)

    def chord(self, others, diagonals, side: np.ndarray) -> Interval:
        """The conditional interval of diagonals given their two triangles' other sides
        (see :func:`chord`), in the triangle inequalities' closed forms."""
        total = side[..., 0] + side[..., 1]
        hi = np.minimum(total, spherical.TWO_PI - total) if self.name == 'sphere' else total
        return np.abs(side[..., 0] - side[..., 1]).max(axis=-1), hi.min(axis=-1)

    def slacks(self, tris: np.ndarray, sides: np.ndarray) -> np.ndarray:
        """Slacks of the conditions of tree triangles ``tris`` (shape (t,)), shape
        (..., t, m), from their sides (shape (..., t, 3), edges ``(i, j), (j, k), (i, k)``)."""
        return sides @ self.slack_signs.T + self.slack_offset

    def least_slacks(self, tris: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """Least value of every slack over boxes of sides (shape (t, 3, 2)): shape (t, m).
        Each slack is linear, so its minimum is at a corner."""
        lo, hi = boxes[..., 0], boxes[..., 1]
        signs = self.slack_signs
        least = np.where(signs > 0, lo[:, None, :], -hi[:, None, :]).sum(axis=-1)
        return least + self.slack_offset

    def scale(self, tris: np.ndarray) -> np.ndarray:
        """Size of each triangle's slacks: 1 (the tolerance is in the edge unit)."""
        return np.ones(len(tris))


_EUCLIDEAN_SIGNS = np.array([[-1.0, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, -1.0]])

#: Spherical triangles of a single vertex (Approach Two), central angles in rad.
SPHERE = TriangleKind('sphere', 'rad', np.pi, 'sign', 3,
                      np.vstack([_EUCLIDEAN_SIGNS, [-1.0, -1.0, -1.0]]),
                      np.array([0.0, 0.0, 0.0, spherical.TWO_PI]))
#: Triangles of a planar loop of revolute joints, lengths in m.
PLANE = TriangleKind('plane', 'm', np.inf, 'sign', 2, _EUCLIDEAN_SIGNS, np.zeros(3))
#: Triangles of a spatial loop of spherical joints, lengths in m, hinged about diagonals.
SPACE = TriangleKind('space', 'm', np.inf, 'dihedral', 3, _EUCLIDEAN_SIGNS, np.zeros(3))


class ConeTetrahedra:
    """Tetrahedra ``(O, i, j, k)`` of a single vertex (Approach One), squared lengths m^2.

    Point ``i`` lies on crease ``i`` at distance ``radii[i]`` from the apex ``O``, so the
    edges ``O i`` are fixed and edge ``(i, k)`` of the loop has squared length
    ``D = r_i^2 + r_k^2 - 2 r_i r_k cos beta``, increasing in the central angle ``beta``
    of the two creases.  A tetrahedron exists iff its Gram matrix is positive
    semidefinite (the slacks: principal minors of its normalised form, :meth:`slacks`), and,
    ``D`` being monotone in ``beta`` edge by edge, iff the spherical triangle of the
    three creases does: projections (:meth:`third_side`) are exact through that map.

    Parameters
    ----------
    radii : ndarray, shape (n,)
        Distances of the points from the apex, m, all ``> 0``.
    tree : ConstructionTree, optional
        The tree whose edge ids the methods take (see :meth:`for_tree`).
    """

    name = 'tetrahedra'
    unit = 'm^2'
    orientation = 'sign'
    dim = 3
    linear = False

    def __init__(self, radii: np.ndarray, tree=None) -> None:
        self.radii = np.asarray(radii, dtype=float)
        self.tree = tree
        if tree is not None:
            i, k = tree.edge_ends.T
            self._sum = self.radii[i] ** 2 + self.radii[k] ** 2      # per edge id, m^2
            self._product = 2.0 * self.radii[i] * self.radii[k]      # per edge id, m^2

    def for_tree(self, tree) -> 'ConeTetrahedra':
        """The kind bound to the edge ids of ``tree``."""
        return self if tree is self.tree else ConeTetrahedra(self.radii, tree)

    def squared(self, edges, angle: np.ndarray) -> np.ndarray:
        """Squared lengths of edges ``edges`` (ids) at central angles ``angle`` (rad), m^2."""
        return self._sum[edges] - self._product[edges] * np.cos(angle)

    def angle(self, edges, squared: np.ndarray) -> np.ndarray:
        """Central angles of edges ``edges`` (ids) of squared lengths ``squared`` (m^2), rad,
        clipped into ``[0, pi]``."""
        cos = (self._sum[edges] - np.asarray(squared)) / self._product[edges]
        return np.arccos(np.clip(cos, -1.0, 1.0))

    def bounds(self, edges: np.ndarray) -> Interval:
        """Range of free edges: ``[(r_i - r_k)^2, (r_i + r_k)^2]``, m^2."""
        return self._sum[edges] - self._product[edges], self._sum[edges] + self._product[edges]

    def children(self, edges, x: np.ndarray, boxes, u1: np.ndarray, u2: np.ndarray):
        """The root-to-leaves draw of a level's two child edges (:func:`children`)."""
        return children(self, edges, x, boxes, u1, u2)

    def chord(self, others: np.ndarray, diagonals: np.ndarray, side: np.ndarray) -> Interval:
        """The conditional interval of diagonals (:func:`chord`)."""
        return chord(self, others, diagonals, side)

    def third_side(self, e1, e2, e3, lo1, hi1, lo2, hi2) -> Interval:
        """Exact range of squared edge ``e3`` when ``e1``, ``e2`` vary in intervals (m^2)."""
        lo, hi = spherical.third_side_interval(self.angle(e1, lo1), self.angle(e1, hi1),
                                               self.angle(e2, lo2), self.angle(e2, hi2))
        return self.squared(e3, lo), self.squared(e3, hi)

    def slacks(self, tris: np.ndarray, sides: np.ndarray) -> np.ndarray:
        """Principal minors of the normalised Gram matrices ``C = R^-1 G R^-1`` of the
        tetrahedra over tree triangles ``tris`` (shape (t,)), from their squared sides
        ``(i, j), (j, k), (i, k)`` (m^2, shape (..., t, 3)); shape (..., t, 4), unitless.

        ``R`` holds the radii of the tetrahedron's three points; ``C`` is congruent to the
        Gram matrix ``G`` of DESIGN.md section 3 (PSD iff ``G`` is) and holds the cosines
        ``c`` of the creases' central angles (unit diagonal).  A symmetric matrix is PSD iff
        all its principal minors are ``>= 0``: the slacks are ``1 - c^2`` of the three
        edges (``(i, j), (j, k), (i, k)``) and ``det C``, which is the Cayley-Menger
        determinant of eq. (2) divided by ``8 r_i^2 r_j^2 r_k^2`` (0 iff the tetrahedron is
        flat).  Unitless, so one tolerance serves every choice of radii.
        """
        r = self.radii[self.tree.triangles[tris]]                       # (t, 3)
        pairs = ((0, 1), (1, 2), (0, 2))
        c = np.stack([(r[:, i] ** 2 + r[:, k] ** 2 - sides[..., q]) / (2 * r[:, i] * r[:, k])
                      for q, (i, k) in enumerate(pairs)], axis=-1)     # (..., t, 3)
        det = 1.0 + 2.0 * c[..., 0] * c[..., 1] * c[..., 2] - np.sum(c * c, axis=-1)
        return np.concatenate([1.0 - c * c, det[..., None]], axis=-1)

    def least_slacks(self, tris: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """Least spherical-triangle slack of each tetrahedron over boxes of its squared
        sides (shape (t, 3, 2)), shape (t, 4), rad: ``<= 0`` where it can be flat."""
        angles = self.angle(self.tree.triangle_edges[tris][..., None], boxes)
        return SPHERE.least_slacks(tris, angles)

    def scale(self, tris: np.ndarray) -> np.ndarray:
        """Size of each tetrahedron's slacks: 1 (they are unitless)."""
        return np.ones(len(tris))


def children(kind, edges, x: np.ndarray, boxes, u1: np.ndarray, u2: np.ndarray):
    """Draw the two child edges of the triangles of a tree level given their parent edge.

    Parameters
    ----------
    kind : simplex kind
    edges : tuple of ndarray, shape (w,)
        Edge ids of the parent and the two children ``c1``, ``c2``.
    x : ndarray, shape (w, count)
        The parent edge's drawn values.
    boxes : tuple of ndarray, shape (w, 1)
        ``lo1, hi1, lo2, hi2``: the children's intervals given the simplices below them.
    u1, u2 : ndarray, shape (w, count)
        Uniforms in ``[0, 1)``.

    Returns
    -------
    y, z : ndarray, shape (w, count)
        ``c1`` uniformly in what ``x`` and ``c2``'s interval leave (the kind's exact third
        side), then ``c2`` uniformly in what ``x`` and ``y`` leave: the simplex forms.
        ``y <= hi1`` and ``z <= hi2`` matter only when rounding empties an interval; then
        they keep a polygon side (``lo = hi``) exact.
    """
    parent, c1, c2 = (e[:, None] for e in edges)
    lo1, hi1, lo2, hi2 = boxes
    y_lo, y_hi = kind.third_side(parent, c2, c1, x, x, lo2, hi2)
    y = np.minimum(uniform_in(u1, np.maximum(y_lo, lo1), np.minimum(y_hi, hi1)), hi1)
    z_lo, z_hi = kind.third_side(parent, c1, c2, x, x, y, y)
    return y, np.minimum(uniform_in(u2, np.maximum(z_lo, lo2), np.minimum(z_hi, hi2)), hi2)


def chord(kind, others: np.ndarray, diagonals: np.ndarray, side: np.ndarray) -> Interval:
    """The values diagonals ``diagonals`` (ids, shape (k,)) can take with every other edge
    fixed: the intersection over their two triangles (other edges ``others``, shape
    (k, 2, 2), values ``side``, shape (count, k, 2, 2)) of the kind's third side.
    Returns ``(lo, hi)``, each shape (count, k)."""
    lo, hi = kind.third_side(others[..., 0], others[..., 1], diagonals[:, None],
                             side[..., 0], side[..., 0], side[..., 1], side[..., 1])
    return lo.max(axis=-1), hi.min(axis=-1)
