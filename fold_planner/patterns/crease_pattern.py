"""Crease patterns with several interior vertices (DESIGN.md section 3, "Several vertices").

Every interior vertex is a single-vertex fold on the engine (its creases counter-clockwise
seen from the pattern's normal, as :func:`~fold_planner.patterns.vertex_pattern.walk_around`
orders them).  A crease between two interior vertices is *shared*: its one fold angle is seen
by both.  The pattern chooses each vertex's construction tree so that shared creases are
ears where it can: a crease that is an ear on both sides is an *exact* coupling (its fold
angle is a monotone function of one diagonal on each side, and the two vertices' DStretches
meet in one affine relation between their ear diagonals); every other shared crease is a
*numerical* coupling, one scalar equation.  A spanning forest of the interior-vertex graph
is made exact greedily, skipping a crease next to one already exact at the same vertex (an
ear's neighbours are no ears), so a pattern whose graph is a forest with no two shared
creases adjacent at a vertex is all exact.

F edges are facet lines: the faces on either side are one rigid panel.  Creases with no
interior vertex at either end fold freely (hinges between boundary vertices).  The sheet
must be a disk: connected, and ``V - E + F = 1`` (a hole would be a region with no face).
"""

from dataclasses import dataclass, replace
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from fold_planner.disjoint_sets import DisjointSets
from fold_planner.patterns.fold_format import FoldDocument, FoldFileError
from fold_planner.patterns.vertex_pattern import measured_sectors, walk_around
from fold_planner.systems.vertex_fold import SingleVertexFold
from fold_planner.tolerances import CLOSURE_LIMIT

#: rad: vertices whose sector angles agree to this (and whose assignment and tree agree)
#: share one SingleVertexFold.
SAME_VERTEX = 1e-12


@dataclass(frozen=True, eq=False)
class InteriorVertex:
    """One interior vertex of a pattern as a single-vertex fold.

    Attributes
    ----------
    vertex : int
        FOLD vertex index.
    edges : ndarray of int, shape (n,)
        FOLD edge of crease ``i`` of :attr:`fold` (counter-clockwise from the crease of
        smallest edge index; F edges merged into panels).
    fold : SingleVertexFold
        Sector angles (rescaled to sum to ``2 pi``), assignment, the chosen tree.
    closure_error : float
        rad, ``|sum of the measured sector angles - 2 pi|`` before rescaling.
    """

    vertex: int
    edges: np.ndarray
    fold: SingleVertexFold
    closure_error: float


@dataclass(frozen=True, eq=False)
class CreasePattern:
    """A crease pattern: its interior vertices, panels and couplings.

    Attributes
    ----------
    doc : FoldDocument
        The document (frame 0 is the flat pattern).
    vertices : tuple of InteriorVertex
        Every interior vertex that has creases, in FOLD vertex order.
    creases : ndarray of int, shape (C,)
        FOLD edges that fold: M, V or U edges between two faces.
    panels : ndarray of int, shape (F,)
        Rigid panel of every face (faces joined by F edges share one).
    shared : ndarray of int, shape (S,)
        FOLD edges of the creases between two interior vertices.
    shared_ends : ndarray of int, shape (S, 2)
        Indices into :attr:`vertices` of the two ends of each shared crease.
    exact : ndarray of bool, shape (S,)
        Which shared creases are ears of both ends' trees (exact couplings).
    """

    doc: FoldDocument
    vertices: Tuple[InteriorVertex, ...]
    creases: np.ndarray
    panels: np.ndarray
    shared: np.ndarray
    shared_ends: np.ndarray
    exact: np.ndarray

    @property
    def exact_couplings(self) -> int:
        """Shared creases that are ears on both sides."""
        return int(self.exact.sum())

    @property
    def numerical_couplings(self) -> int:
        """Shared creases that stay one scalar equation each."""
        return int((~self.exact).sum())

    def with_folds(self, folds: Sequence[SingleVertexFold]) -> 'CreasePattern':
        """The pattern with every interior vertex over the fold (another chart: same
        sector angles, another tree) in ``folds``; an exact coupling stays exact while it
        is an ear of both new trees."""
        vertices = tuple(replace(v, fold=f) for v, f in zip(self.vertices, folds))
        ear = [[e not in v.edges[v.fold.tree.diagonals].ravel() for v in
                (vertices[a], vertices[b])] for e, (a, b) in zip(self.shared.tolist(),
                                                                 self.shared_ends.tolist())]
        exact = self.exact & np.array([all(pair) for pair in ear], dtype=bool)
        return replace(self, vertices=vertices, exact=exact.reshape(self.exact.shape))


def _on_boundary(doc: FoldDocument) -> np.ndarray:
    """Vertices on a B edge or an edge of one face, bool (V,)."""
    boundary = (doc.edges_assignment == 'B') | (doc.edges_faces < 0).any(axis=1)
    out = np.zeros(len(doc.flat_coords), bool)
    out[doc.edges_vertices[boundary].ravel()] = True
    return out


def _check_disk(doc: FoldDocument) -> None:
    """Connected, with Euler characteristic 1: a disk (holes are refused)."""
    v, e, f = len(doc.flat_coords), len(doc.edges_vertices), len(doc.faces_vertices)
    sets = DisjointSets(v)
    for a, b in doc.edges_vertices.tolist():
        sets.union(a, b)
    parts = len({sets.find(p) for p in range(v)})
    if parts != 1 or v - e + f != 1:
        why = (f'{parts} separate pieces' if parts != 1 else
               f'V - E + F = {v - e + f}: it has {1 - (v - e + f)} hole(s)')
        raise FoldFileError(f'faces_vertices: the sheet is not a disk ({why}); cut patterns '
                            'with holes or several pieces into disks')
    pinch = _pinched(doc)
    if pinch is not None:
        raise FoldFileError(f'faces_vertices: the sheet is not a disk: its faces at vertex '
                            f'{pinch} form separate fans (a pinch: they meet at that point '
                            'only)')


def _pinched(doc: FoldDocument) -> Optional[int]:
    """A vertex whose faces do not form one fan (joined through the edges at it), or None."""
    slot = {(v, f): k for k, (v, f) in enumerate(
        (v, f) for f, face in enumerate(doc.faces_vertices) for v in face)}
    sets = DisjointSets(len(slot))
    for (a, b), (left, right) in zip(doc.edges_vertices.tolist(), doc.edges_faces.tolist()):
        if left >= 0 and right >= 0:
            for p in (a, b):
                sets.union(slot[p, left], slot[p, right])
    fans: Dict[int, set] = {}
    for (v, _), k in slot.items():
        fans.setdefault(v, set()).add(sets.find(k))
    return next((v for v, roots in fans.items() if len(roots) > 1), None)


def _panels(doc: FoldDocument) -> np.ndarray:
    """Panel id per face: faces joined by F edges are one panel (ids 0..P-1)."""
    count = len(doc.faces_vertices)
    sets = DisjointSets(count)
    flat = (doc.edges_assignment == 'F') & (doc.edges_faces >= 0).all(axis=1)
    for left, right in doc.edges_faces[flat].tolist():
        sets.union(left, right)
    return np.unique([sets.find(f) for f in range(count)], return_inverse=True)[1]


def _vertex(doc: FoldDocument, apex: int) -> Tuple[List[int], float, np.ndarray]:
    """Crease edges (ccw), closure error and rescaled sector angles of an interior vertex."""
    spokes, _ = walk_around(doc, apex)
    creases = [k for k, e in enumerate(spokes) if doc.edges_assignment[e] != 'F']
    if len(creases) < 3:
        raise FoldFileError(f'vertex {apex}: {len(creases)} creases meet there; an interior '
                            'vertex needs 0 or at least 3 (a straight crease through a vertex '
                            'is not supported yet: merge its two edges)')
    sectors = measured_sectors(doc, apex, spokes, creases)
    closure = abs(float(sectors.sum()) - 2 * np.pi)
    if closure > CLOSURE_LIMIT:
        raise FoldFileError(f'sector angles at vertex {apex} sum to '
                            f'{np.degrees(sectors.sum()):.9g} deg, {closure:.3g} rad off 2 pi '
                            f'(limit {CLOSURE_LIMIT:g} rad): the pattern is not developable')
    return [spokes[k] for k in creases], closure, sectors * (2 * np.pi / sectors.sum())


def ear_tree(n: int, ears: List[int]) -> List[Tuple[int, int, int]]:
    """A triangulation of the n-gon in which every crease of ``ears`` (pairwise not
    adjacent, mod n) is an ear: the triangles ``(i - 1, i, i + 1)``, then a fan of what is
    left from its first corner."""
    rest = [i for i in range(n) if i not in set(ears)]
    tris = [tuple(sorted(((i - 1) % n, i, (i + 1) % n))) for i in ears]
    tris += [tuple(sorted((rest[0], rest[k], rest[k + 1]))) for k in range(1, len(rest) - 1)]
    return tris


def _exact(ends: np.ndarray, local: np.ndarray, degree: np.ndarray) -> np.ndarray:
    """Greedy exact couplings: a spanning forest of the vertex graph, skipping a crease
    whose position at either end neighbours one already exact there."""
    sets = DisjointSets(len(degree))
    taken: Dict[int, set] = {v: set() for v in range(len(degree))}
    exact = np.zeros(len(ends), bool)
    for s, (u, v) in enumerate(ends.tolist()):
        near = any((local[s, j] + d) % degree[w] in taken[w]
                   for j, w in enumerate((u, v)) for d in (-1, 1))
        if near or sets.find(u) == sets.find(v):
            continue
        sets.union(u, v)
        exact[s] = True
        taken[u].add(int(local[s, 0]))
        taken[v].add(int(local[s, 1]))
    return exact


def _shared_fold(folds: Dict[tuple, SingleVertexFold], sectors: np.ndarray, tree,
                 assignment: str) -> SingleVertexFold:
    """One SingleVertexFold per distinct vertex (sector angles equal to ``SAME_VERTEX``
    rad, assignment, tree): a tessellation's vertices share their DStretch, charts and
    centres."""
    key = (tuple(np.round(sectors / SAME_VERTEX).astype(np.int64).tolist()), assignment,
           str(tree))
    if key not in folds:
        folds[key] = SingleVertexFold(sectors, tree=tree, assignment=assignment)
    return folds[key]


def crease_pattern(doc: FoldDocument) -> CreasePattern:
    """The crease pattern of a FOLD document (from
    :func:`~fold_planner.patterns.fold_format.read_fold`).

    Raises
    ------
    FoldFileError
        Not a disk, an interior vertex with 1 or 2 creases, a sector of pi or more, or
        sector angles that miss ``2 pi`` by more than :data:`CLOSURE_LIMIT`.
    """
    _check_disk(doc)
    letters = doc.edges_assignment
    folding = np.isin(letters, ('M', 'V', 'U')) & (doc.edges_faces >= 0).all(axis=1)
    at = [np.flatnonzero((doc.edges_vertices == v).any(axis=1) & folding)
          for v in range(len(doc.flat_coords))]
    apexes = [v for v in np.flatnonzero(~_on_boundary(doc)).tolist() if len(at[v])]
    walked = [_vertex(doc, v) for v in apexes]
    index = {int(v): k for k, v in enumerate(apexes)}
    position = {(k, int(e)): i for k, (edges, _, _) in enumerate(walked)
                for i, e in enumerate(edges)}
    shared = np.array([e for e in np.flatnonzero(folding)
                       if all(int(v) in index for v in doc.edges_vertices[e])], dtype=int)
    ends = np.array([[index[int(v)] for v in doc.edges_vertices[e]] for e in shared],
                    dtype=int).reshape(-1, 2)
    local = np.array([[position[(int(u), int(e))] for u in pair]
                      for e, pair in zip(shared, ends)], dtype=int).reshape(-1, 2)
    degree = np.array([len(edges) for edges, _, _ in walked], dtype=int)
    exact = _exact(ends, local, degree)
    ears: Dict[int, List[int]] = {k: [] for k in range(len(apexes))}
    for (u, v), (i, j) in zip(ends[exact].tolist(), local[exact].tolist()):
        ears[u].append(i)
        ears[v].append(j)
    folds: Dict[tuple, SingleVertexFold] = {}
    vertices = tuple(
        InteriorVertex(v, np.array(edges), _shared_fold(
            folds, sectors, ear_tree(len(edges), ears[k]) if ears[k] else 'fan:0',
            ''.join(letters[edges])), closure)
        for k, (v, (edges, closure, sectors)) in enumerate(zip(apexes, walked)))
    return CreasePattern(doc, vertices, np.flatnonzero(folding), _panels(doc), shared, ends,
                         exact)
