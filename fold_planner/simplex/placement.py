"""The simplex placement procedure of Theorem 1 (forward kinematics) and its inverse.

Placement walks the construction tree from its root edge, one level at a time, vectorised
over a batch and over the triangles of a level: the root edge is laid down, then each
simplex is placed from the one it shares an edge (a face, for tetrahedra) with:

* ``sphere``: on the unit sphere, by :func:`fold_planner.simplex.kinematics.place_tree`;
* ``plane``: trilateration in R^2 with the triangle's orientation sign;
* ``tetrahedra``: trilateration in R^3 from the apex ``O`` (the origin) and the shared
  face, with the tetrahedron's orientation sign;
* ``space``: rotation about the shared edge by the diagonal's dihedral angle.

Orientation data, and their measurement from points (:func:`orientations`):

* a sign per tree triangle ``(i, j, k)``, ``i < j < k``: ``sign(det[P_j - P_i, P_k - P_i])``
  in the plane, ``sign(det[P_i, P_j, P_k])`` (the apex at the origin) on the sphere and
  for tetrahedra; 0 when degenerate.
* a dihedral angle per diagonal ``d = (i, k)``, ``i < k``, shared by the triangles
  ``T1, T2 = diagonal_triangles[d]`` with third points ``x1``, ``x2``:
  ``dihedral(P_i, P_k, P_x1, P_x2)`` (:func:`fold_planner.geometry.euclidean.dihedral`),
  in ``(-pi, pi]``: ``pi`` is flat (the quadrilateral ``i x1 k x2`` in one plane).
"""

from functools import lru_cache
from typing import Tuple

import numpy as np

from fold_planner.geometry import euclidean
from fold_planner.simplex import kernels, kinematics
from fold_planner.simplex.construction_tree import ConstructionTree


def place(tree: ConstructionTree, kind, values: np.ndarray,
          orientation: np.ndarray) -> np.ndarray:
    """Points of the loop from edge values and orientation data.

    Parameters
    ----------
    tree : ConstructionTree
    kind : simplex kind (:mod:`fold_planner.simplex.kinds`)
    values : ndarray, shape (..., 2 n - 3)
        Every edge's value by edge id (``DStretch.lengths``), in the kind's unit.
    orientation : ndarray
        Signs, shape (..., n - 2), or for ``space`` dihedral angles, shape (..., n - 3), rad.

    Returns
    -------
    ndarray, shape (..., n, dim)
        Points in the placement frame (root edge along an axis), m; unit vectors on the
        sphere.
    """
    if kind.name == 'sphere':
        return kinematics.place_tree(tree, values, np.asarray(orientation))
    if kernels.compiled_for(tree.n):
        if kind.name == 'tetrahedra':
            return kernels.place_cone(tree, kind.radii, values, orientation)
        return kernels.place_loop(tree, values, orientation,
                                  _hinges(tree) if kind.name == 'space' else None)
    batch = values.shape[:-1]
    points = np.zeros(batch + (tree.n, kind.dim))
    u, v = tree.edge_endpoints(tree.root_edge)
    _place_root(kind, tree.root_edge, values, points, u, v)
    levels = tree.levels
    if kind.name == 'space' and len(levels[0]) == 2:    # the second root triangle hinges on
        # the first one's third point: place them one after the other
        levels = (levels[0][:1], levels[0][1:]) + levels[1:]
    for level in levels:
        a, b, c = tree.placement[level].T
        ab = values[..., tree.parent_edge[level]]
        ac, bc = (values[..., e] for e in tree.child_edges[level].T)
        pa, pb = points[..., a, :], points[..., b, :]
        if kind.name == 'plane':
            new = euclidean.place_in_plane(pa, pb, ab, ac, bc, orientation[..., level])
        elif kind.name == 'space':
            new = _hinged(tree, level, points, pa, pb, ac, bc, orientation)
        else:
            r2 = kind.radii[c] ** 2
            new = euclidean.place_in_space(np.zeros(3), pa, pb, r2, ac, bc,
                                           orientation[..., level])
        points[..., c, :] = new
    return points


def _place_root(kind, root: int, values: np.ndarray, points: np.ndarray, u: int, v: int):
    """Lay the root edge ``(u, v)`` down in ``points`` (in place)."""
    if kind.name == 'tetrahedra':
        beta = kind.angle(root, values[..., root])
        points[..., u, 2] = kind.radii[u]
        points[..., v, 0] = kind.radii[v] * np.sin(beta)
        points[..., v, 2] = kind.radii[v] * np.cos(beta)
    else:
        points[..., v, 0] = values[..., root]


@lru_cache(maxsize=64)
def _hinges(tree: ConstructionTree) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per triangle: the diagonal it is placed across (-1 for the first triangle), the
    third point of the triangle on the other side, and the factor (+1 or -1) that turns
    that diagonal's dihedral angle into the rotation about ``A -> B`` of the placement."""
    m = len(tree.triangles)
    diagonal = np.full(m, -1)
    reference = np.full(m, -1)
    factor = np.ones(m)
    for t in range(m):
        d = int(tree.parent_edge[t]) - tree.n
        first = tree.levels[0][0]
        if d < 0 or t == first:
            continue
        t1, t2 = tree.diagonal_triangles[d]
        other = t1 if t == t2 else t2
        i, k = tree.diagonals[d]
        reference[t] = next(int(p) for p in tree.triangles[other] if p not in (i, k))
        diagonal[t] = d
        a = tree.placement[t, 0]
        factor[t] = (1.0 if t == t2 else -1.0) * (1.0 if a == i else -1.0)
    return diagonal, reference, factor


def _hinged(tree, level, points, pa, pb, ac, bc, dihedrals) -> np.ndarray:
    """Third points of the ``space`` triangles of one level, hinged on their parent edge."""
    diagonal, reference, factor = _hinges(tree)
    d, ref = diagonal[level], reference[level]
    x = points[..., np.maximum(ref, 0), :].copy()
    x[..., ref < 0, :] = (0.0, 1.0, 0.0)            # the first triangle: the x-y plane, +y
    angle = 0.0
    if dihedrals.shape[-1]:                         # n = 3: no diagonal, nothing to turn
        angle = np.where(d >= 0, dihedrals[..., np.maximum(d, 0)] * factor[level], 0.0)
    return euclidean.hinge_place(pa, pb, x, ac, bc, angle)


def measure(tree: ConstructionTree, kind, points: np.ndarray) -> np.ndarray:
    """Every edge's value from points, shape (..., 2 n - 3), the kind's unit (inverse)."""
    if kind.name == 'sphere':
        return kinematics.edge_lengths(tree, points)
    ends = tree.edge_ends
    diff = points[..., ends[:, 1], :] - points[..., ends[:, 0], :]
    squared = np.sum(diff * diff, axis=-1)
    return squared if kind.name == 'tetrahedra' else np.sqrt(squared)


def orientations(tree: ConstructionTree, kind, points: np.ndarray) -> np.ndarray:
    """Orientation data measured from points (see the module docstring): signs, shape
    (..., n - 2), int8, or dihedral angles, shape (..., n - 3), rad."""
    if kind.orientation == 'dihedral':
        t1, t2 = tree.diagonal_triangles.T
        third = [_third_points(tree, t) for t in (t1, t2)]
        i, k = tree.diagonals.T
        return euclidean.dihedral(points[..., i, :], points[..., k, :],
                                  points[..., third[0], :], points[..., third[1], :])
    p = points[..., tree.triangles, :]
    if kind.name == 'plane':
        det = euclidean.plane_orientation(p[..., 0, :], p[..., 1, :], p[..., 2, :])
    else:
        det = np.linalg.det(p)
    return np.sign(det).astype(np.int8)


def _third_points(tree: ConstructionTree, triangles: np.ndarray) -> np.ndarray:
    """The point of each triangle ``triangles[d]`` not on diagonal ``d``, shape (n - 3,)."""
    tri = tree.triangles[triangles]
    on = (tri == tree.diagonals[:, :1]) | (tri == tree.diagonals[:, 1:])
    return tri[~on].reshape(-1)
