"""Construction trees of Euclidean tetrahedra over any set of points (Theorem 1 in R^3).

A tree is a value: ``K`` tetrahedra over the points ``0..m-1``, each given as its four point
ids sorted ascending.  Tetrahedron 0 is the root; every later one shares a face (three
points) with an earlier one and brings exactly one new point, so ``m = K + 3`` and the
placement procedure of the paper's Section II places every point once: the root from its
six squared edge lengths and its orientation sign, each later tetrahedron's new point by
trilateration from the face (:func:`fold_planner.geometry.euclidean.place_in_space`) with
its sign.  Two tetrahedra that share a face are adjacent in the tree (the relative
configuration is the sign: a reflection through the face or not).

Edges are the point pairs of the tetrahedra, numbered in order of first appearance (pairs
of a tetrahedron ``(t0, t1, t2, t3)`` taken as ``01, 02, 03, 12, 13, 23``).  The sign of a
tetrahedron is ``sign(det[P(t1) - P(t0), P(t2) - P(t0), P(t3) - P(t0)])``.
"""

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.geometry import euclidean

#: Point pairs of a tetrahedron ``(t0, t1, t2, t3)`` in edge-slot order.
SLOTS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


@dataclass(frozen=True, eq=False)
class TetrahedronTree:
    """A construction tree of tetrahedra over ``m`` points.

    Attributes
    ----------
    m : int
        Number of points, ``K + 3``.
    tetrahedra : ndarray of int, shape (K, 4)
        Point ids of each tetrahedron, ascending.
    edges : ndarray of int, shape (E, 2)
        Point pairs ``(a, b)``, ``a < b``, of the edge ids.
    slot_edges : ndarray of int, shape (K, 6)
        Edge id of each tetrahedron's six pairs (:data:`SLOTS`).
    new_point : ndarray of int, shape (K,)
        The point each tetrahedron places (for the root: ``t3``; ``t0, t1, t2`` are placed
        as its base triangle).
    position : ndarray of int, shape (K,)
        Position ``0..3`` of the new point in the sorted tetrahedron.
    faces : ndarray of int, shape (K, 3)
        The three placed points the new point is trilaterated from, ascending.
    parent : ndarray of int, shape (K,)
        The earlier tetrahedron holding that face (-1 for the root).
    reach : ndarray of int, shape (K, 3)
        Edge ids from the new point to ``faces[:, 0]``, ``faces[:, 1]``, ``faces[:, 2]``.
    face_edges : ndarray of int, shape (K, 3)
        Edge ids of the face's pairs ``01, 02, 12``.
    """

    m: int
    tetrahedra: np.ndarray
    edges: np.ndarray
    slot_edges: np.ndarray
    new_point: np.ndarray
    position: np.ndarray
    faces: np.ndarray
    parent: np.ndarray
    reach: np.ndarray
    face_edges: np.ndarray

    @property
    def face_signs(self) -> np.ndarray:
        """``(-1)^(3 - position)``, shape (K,): the sign of a tetrahedron times this is
        ``sign(det[f1 - f0, f2 - f0, q - f0])`` for its face ``f`` and new point ``q``."""
        return np.where((3 - self.position) % 2 == 0, 1, -1)

    def edge_id(self, a: int, b: int) -> int:
        """Edge id of points ``{a, b}``; FoldInputError when no tetrahedron has that edge."""
        pair = (min(a, b), max(a, b))
        hit = np.flatnonzero((self.edges[:, 0] == pair[0]) & (self.edges[:, 1] == pair[1]))
        if not hit.size:
            raise FoldInputError(f'links: ({a}, {b}) is an edge of no tetrahedron of the tree '
                                 '(every link must be an edge of a simplex)')
        return int(hit[0])


def _as_tetrahedra(tetrahedra) -> np.ndarray:
    """The tetrahedra as an int array (K, 4) of sorted, distinct, non-negative ids."""
    try:
        arr = np.asarray(tetrahedra)
        ints = arr.astype(int)
    except (TypeError, ValueError):
        raise FoldInputError(f'tetrahedra: {tetrahedra!r} is not a list of point quadruples') \
            from None
    if arr.ndim != 2 or arr.shape[1] != 4 or not len(arr) or not np.all(ints == arr):
        raise FoldInputError(f'tetrahedra: need a list of K >= 1 quadruples of integer point '
                             f'ids, got shape {arr.shape}')
    budget.check_work('tetrahedra', len(arr), budget.MAX_CREASES, 'tetrahedra')
    ints = np.sort(ints, axis=1)
    bad = np.flatnonzero((ints[:, 0] < 0) | np.any(ints[:, 1:] == ints[:, :-1], axis=1))
    if bad.size:
        raise FoldInputError(f'tetrahedra[{bad[0]}] = {arr[bad[0]].tolist()}: four distinct '
                             'point ids >= 0 are needed')
    return ints


def _attach(tets: np.ndarray) -> Tuple[List[int], List[int], List[Tuple[int, ...]]]:
    """New point, parent and face of every tetrahedron, checking that each later one
    shares a face with an earlier one and brings exactly one new point."""
    placed = set(tets[0].tolist())
    faces: Dict[Tuple[int, ...], int] = {}
    new, parent, face_of = [int(tets[0, 3])], [-1], [tuple(tets[0, :3].tolist())]
    for k, tet in enumerate(tets.tolist()):
        if k:
            fresh = [p for p in tet if p not in placed]
            face = tuple(p for p in tet if p in placed)
            if len(fresh) != 1 or face not in faces:
                raise FoldInputError(
                    f'tetrahedra[{k}] = {tet}: each tetrahedron after the first must share a '
                    'face (three points) with an earlier one and add exactly one new point')
            placed.add(fresh[0])
            new.append(fresh[0])
            parent.append(faces[face])
            face_of.append(face)
        for drop in range(4):
            faces.setdefault(tuple(tet[:drop] + tet[drop + 1:]), k)
    return new, parent, face_of


def make_tetrahedron_tree(tetrahedra: Sequence[Sequence[int]]) -> TetrahedronTree:
    """Validate ``tetrahedra`` (shape (K, 4), point ids ``0..K+2``) into a tree.

    Raises
    ------
    FoldInputError
        Not quadruples of distinct ids, a tetrahedron that shares no face with an earlier
        one or brings not exactly one new point, or ids that are not ``0..K+2``.
    """
    tets = _as_tetrahedra(tetrahedra)
    new, parent, faces = _attach(tets)
    m = len(tets) + 3
    if sorted(set(tets.ravel().tolist())) != list(range(m)):
        raise FoldInputError(f'tetrahedra: the points must be numbered 0..{m - 1} '
                             f'(K + 2 for K = {len(tets)} tetrahedra)')
    ids: Dict[Tuple[int, int], int] = {}
    slot_edges = np.array([[ids.setdefault((int(t[a]), int(t[b])), len(ids)) for a, b in SLOTS]
                           for t in tets])
    new_point = np.array(new)
    position = np.argmax(tets == new_point[:, None], axis=1)
    faces = np.array(faces)
    reach = np.array([[ids[(min(q, f), max(q, f))] for f in face.tolist()]
                      for q, face in zip(new, faces)])
    face_edges = np.array([[ids[(int(f[a]), int(f[b]))] for a, b in ((0, 1), (0, 2), (1, 2))]
                           for f in faces])
    return TetrahedronTree(m, tets, np.array(list(ids), dtype=int).reshape(-1, 2), slot_edges,
                           new_point, position, faces, np.array(parent), reach, face_edges)


def place_points(tree: TetrahedronTree, squared: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """The placement procedure of Theorem 1 (B): points from shape and orientation data.

    Parameters
    ----------
    tree : TetrahedronTree
    squared : ndarray, shape (..., E)
        Squared length of every edge, m^2.
    signs : ndarray, shape (..., K)
        Orientation sign of every tetrahedron, -1, 0 or 1.

    Returns
    -------
    ndarray, shape (..., m, 3)
        Points, m: ``t0`` of the root at the origin, ``t1`` on ``+x``, ``t2`` in the
        ``xy`` plane with ``y >= 0``.  Placements on a degenerate face are the fixed choices
        of :func:`~fold_planner.geometry.euclidean.place_in_space` (super-singular).
    """
    points = np.zeros(squared.shape[:-1] + (tree.m, 3))
    t1, t2 = tree.faces[0, 1:]
    d01, d02, d12 = (squared[..., e] for e in tree.slot_edges[0, [0, 1, 3]])
    r = np.sqrt(d01)
    x = np.where(r > 0, (d01 + d02 - d12) / np.where(r > 0, 2.0 * r, 1.0), 0.0)
    points[..., t1, 0] = r
    points[..., t2, 0] = x
    points[..., t2, 1] = np.sqrt(np.maximum(d02 - x * x, 0.0))
    for k, face in enumerate(tree.faces):
        o, a, b = (points[..., p, :] for p in face)
        sq = (squared[..., e] for e in tree.reach[k])
        points[..., tree.new_point[k], :] = euclidean.place_in_space(
            o, a, b, *sq, signs[..., k] * tree.face_signs[k])
    return points


def measure_points(tree: TetrahedronTree, points: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Squared edge lengths (..., E), m^2, and determinants (..., K), m^3, of the
    tetrahedra ``det[P(t1) - P(t0), P(t2) - P(t0), P(t3) - P(t0)]`` from points (..., m, 3)."""
    a, b = tree.edges.T
    diff = points[..., a, :] - points[..., b, :]
    t = tree.tetrahedra
    volume = euclidean.tetrahedron_volume(*(points[..., t[:, i], :] for i in range(4)))
    return np.sum(diff * diff, axis=-1), 6.0 * volume
