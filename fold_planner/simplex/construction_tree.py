"""Construction trees: triangulations of the spherical n-gon ``P[0..n-1]``.

A tree is a value: ``n - 2`` triangles ``(i, j, k)`` with ``i < j < k`` and the
``n - 3`` diagonals ``(i, k)`` they introduce, listed in order of first
appearance (edges of a triangle taken as ``(i, j), (j, k), (i, k)``).

Edges are numbered in one array: polygon side ``(i, i + 1 mod n)`` is edge
``i`` (its length is the sector angle ``alpha[i]``), diagonal ``d`` is edge
``n + d`` (its length is the shape parameter ``beta[d]``).

For traversal the tree is rooted at a central edge: a diagonal in the middle
of a longest path of the tree (for ``n = 3``, side 0).  Every triangle then has
one parent edge, placed before it, and two child edges; ``levels`` groups the
triangles by distance from the root so that placement and sampling vectorise
over a level.  The vertex triple ``placement[t] = (A, B, C)`` is a cyclic
rotation of ``(i, j, k)`` with ``AB`` the parent edge, so
``sign(det[A, B, C]) == sign(det[P[i], P[j], P[k]])``.
"""

from collections import deque
from dataclasses import dataclass, field
from functools import cached_property
import re
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner.errors import FoldInputError

TreeSpec = Union[str, Sequence[Sequence[int]], 'ConstructionTree']


def _side_id(u: int, v: int, n: int) -> Optional[int]:
    """Edge id of polygon side ``{u, v}``, or None if ``{u, v}`` is a diagonal."""
    if (u + 1) % n == v:
        return u
    if (v + 1) % n == u:
        return v
    return None


@dataclass(frozen=True, eq=False)
class ConstructionTree:
    """A triangulation of the n-gon as a tree of triangles.

    Attributes
    ----------
    n : int
        Number of polygon vertices (creases).
    triangles : ndarray of int, shape (n - 2, 3)
        Vertex triples, each sorted ascending.
    diagonals : ndarray of int, shape (n - 3, 2)
        Diagonal endpoints ``(i, k)``, ``i < k``.
    triangle_edges : ndarray of int, shape (n - 2, 3)
        Edge ids of ``(i, j), (j, k), (i, k)`` of each triangle.
    diagonal_triangles : ndarray of int, shape (n - 3, 2)
        The two triangles sharing each diagonal.
    fan_anchor : int or None
        ``K`` for the tree ``fan:K``.
    root_edge : int
        Edge id of the central edge the traversal starts from.
    parent_edge : ndarray of int, shape (n - 2,)
        Edge id each triangle is attached by.
    placement : ndarray of int, shape (n - 2, 3)
        ``(A, B, C)`` per triangle: ``AB`` is the parent edge, ``C`` the new vertex.
    child_edges : ndarray of int, shape (n - 2, 2)
        Edge ids of ``AC`` and ``BC``.
    levels : tuple of ndarray of int
        Triangles grouped by distance from the root edge.
    """

    n: int
    triangles: np.ndarray
    diagonals: np.ndarray
    triangle_edges: np.ndarray
    diagonal_triangles: np.ndarray
    fan_anchor: Optional[int] = None
    root_edge: int = field(init=False)
    parent_edge: np.ndarray = field(init=False)
    child_edges: np.ndarray = field(init=False)
    placement: np.ndarray = field(init=False)
    levels: Tuple[np.ndarray, ...] = field(init=False)

    def __post_init__(self) -> None:
        root_edge, parent_edge, levels = _root(self)
        object.__setattr__(self, 'root_edge', root_edge)
        object.__setattr__(self, 'parent_edge', parent_edge)
        object.__setattr__(self, 'levels', levels)
        placement = np.array([_placement(self, t) for t in range(len(self.triangles))])
        object.__setattr__(self, 'placement', placement)
        object.__setattr__(self, '_edge_of', {frozenset(self.edge_endpoints(e)): e
                                              for e in range(2 * self.n - 3)})
        object.__setattr__(self, '_triangle_of', {tuple(int(v) for v in tri): t
                                                  for t, tri in enumerate(self.triangles)})
        object.__setattr__(self, 'child_edges', np.array(
            [[self.edge_id(a, c), self.edge_id(b, c)] for a, b, c in placement],
            dtype=int).reshape(-1, 2))

    @cached_property
    def edge_ends(self) -> np.ndarray:
        """Vertex pair of every edge id, shape (2 n - 3, 2)."""
        return np.array([self.edge_endpoints(e) for e in range(2 * self.n - 3)]).reshape(-1, 2)

    @cached_property
    def fan_spokes(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For ``fan:K``: vertices ``K+1 .. K+n-1``, edge ids ``{K, K+m}``, triangles ``m``."""
        n, k = self.n, self.fan_anchor
        others = (k + np.arange(1, n)) % n
        spokes = np.array([self.edge_id(k, int(j)) for j in others])
        tris = np.array([self.triangle_of(k, int(j), int((j + 1) % n)) for j in others[:-1]])
        return others, spokes, tris

    @property
    def spec(self) -> str:
        """The tree as a string accepted by :func:`make_tree`."""
        if self.fan_anchor is not None:
            return f'fan:{self.fan_anchor}'
        return ';'.join(','.join(str(int(v)) for v in t) for t in self.triangles)

    @property
    def label(self) -> str:
        """The tree for messages: :attr:`spec`, shortened past 60 characters."""
        spec = self.spec
        return spec if len(spec) <= 60 else f'{spec[:40]}... ({len(self.triangles)} triangles)'

    def edge_id(self, u: int, v: int) -> int:
        """Edge id of the side or tree diagonal joining vertices ``u`` and ``v``."""
        return self._edge_of[frozenset((u, v))]

    def triangle_of(self, u: int, v: int, w: int) -> int:
        """Index of the tree triangle with vertices ``{u, v, w}``."""
        return self._triangle_of[tuple(sorted((u, v, w)))]

    def edge_endpoints(self, edge: int) -> Tuple[int, int]:
        """Vertex pair of an edge id."""
        if edge < self.n:
            return edge, (edge + 1) % self.n
        i, k = self.diagonals[edge - self.n]
        return int(i), int(k)


def fan(n: int, anchor: int = 0) -> ConstructionTree:
    """The anchored fan ``fan:K``: every diagonal starts at crease ``anchor``."""
    if not 0 <= anchor < n:
        raise FoldInputError(f'tree: fan anchor {anchor} is not a crease index in [0, {n - 1}]')
    tris = [sorted((anchor, (anchor + m) % n, (anchor + m + 1) % n)) for m in range(1, n - 1)]
    return _build(n, tris, fan_anchor=anchor)


def balanced(n: int) -> ConstructionTree:
    """A triangulation of depth about ``log2 n``, by recursive halving of the polygon."""
    tris = []
    stack = [(0, n - 1)]
    while stack:
        lo, hi = stack.pop()
        if hi - lo < 2:
            continue
        mid = (lo + hi) // 2
        tris.append([lo, mid, hi])
        stack += [(lo, mid), (mid, hi)]
    return _build(n, tris, fan_anchor=None)


def from_triangles(n: int, triangles: Sequence[Sequence[int]]) -> ConstructionTree:
    """An explicit tree, validated: a triangulation of the n-gon."""
    tris = []
    try:
        rows = [list(tri) for tri in triangles]
    except TypeError:
        raise FoldInputError(f'tree: {triangles!r} is not a list of triangles') from None
    for t, tri in enumerate(rows):
        try:
            vals = [int(v) for v in tri]
        except (TypeError, ValueError):
            vals = None
        if vals is None or vals != tri:
            raise FoldInputError(f'tree: triangle {t} {tri!r} must hold integer crease indices')
        if len(vals) != 3 or len(set(vals)) != 3 or not all(0 <= v < n for v in vals):
            raise FoldInputError(
                f'tree: triangle {t} {tuple(vals)} must be 3 distinct crease indices '
                f'in [0, {n - 1}]')
        tris.append(sorted(vals))
    if len(tris) != n - 2:
        raise FoldInputError(f'tree: a triangulation of {n} creases has {n - 2} triangles, '
                             f'got {len(tris)}')
    if len({tuple(t) for t in tris}) != len(tris):
        raise FoldInputError('tree: a triangle is listed twice')
    return _build(n, tris, fan_anchor=None)


def make_tree(spec: TreeSpec, n: int) -> ConstructionTree:
    """Make a tree from ``'fan:K'``, ``'i,j,k;i,j,k;...'``, a triangle list or a tree.

    Raises
    ------
    FoldInputError
        If the spec does not describe a triangulation of the n-gon.
    """
    if isinstance(spec, ConstructionTree):
        if spec.n != n:
            raise FoldInputError(f'tree: built for {spec.n} creases, the fold has {n}')
        return spec
    if not isinstance(spec, (str, list, tuple, np.ndarray)):
        raise FoldInputError(f"tree: {spec!r} is neither 'fan:K', a triangle string nor a "
                             'list of triangles')
    if isinstance(spec, str):
        text = spec.strip()
        match = re.fullmatch(r'fan(?::(-?\d+))?', text)
        if match:
            return fan(n, int(match.group(1) or 0))
        try:
            triangles = [[int(v) for v in part.split(',')] for part in text.split(';') if part]
        except ValueError:
            raise FoldInputError(
                f"tree: {spec!r} is neither 'fan:K' nor triangles like '1,3,5;1,2,3'") from None
        return from_triangles(n, triangles)
    return from_triangles(n, spec)


def _build(n: int, tris: List[List[int]], fan_anchor: Optional[int]) -> ConstructionTree:
    diag_index = {}
    diagonals = []
    side_count = np.zeros(n, dtype=int)
    edges = np.empty((len(tris), 3), dtype=int)
    for t, (i, j, k) in enumerate(tris):
        for e, (u, v) in enumerate(((i, j), (j, k), (i, k))):
            side = _side_id(u, v, n)
            if side is not None:
                side_count[side] += 1
                edges[t, e] = side
                continue
            if (u, v) not in diag_index:
                diag_index[(u, v)] = len(diagonals)
                diagonals.append((u, v))
            edges[t, e] = n + diag_index[(u, v)]
    if np.any(side_count != 1):
        side = int(np.flatnonzero(side_count != 1)[0])
        raise FoldInputError(f'tree: polygon side ({side}, {(side + 1) % n}) is in '
                             f'{side_count[side]} triangles; a triangulation covers it once')
    diag = np.array(diagonals, dtype=int).reshape(-1, 2)
    if len(diag) != n - 3:
        raise FoldInputError(f'tree: a triangulation of {n} creases has {n - 3} diagonals, '
                             f'got {len(diag)}')
    crossing = _crossing(diag)
    if crossing is not None:
        p, q = crossing
        raise FoldInputError(f'tree: diagonals {tuple(diag[p].tolist())} and '
                             f'{tuple(diag[q].tolist())} cross')
    owners = [[] for _ in range(len(diag))]
    for t in range(len(tris)):
        for e in edges[t]:
            if e >= n:
                owners[e - n].append(t)
    for dgn, own in enumerate(owners):
        if len(own) != 2:
            raise FoldInputError(f'tree: diagonal {tuple(diag[dgn])} is in {len(own)} triangles; '
                                 'in a tree of triangles it joins exactly 2')
    return ConstructionTree(n=n, triangles=np.array(tris, dtype=int).reshape(-1, 3),
                            diagonals=diag, triangle_edges=edges,
                            diagonal_triangles=np.array(owners, dtype=int).reshape(-1, 2),
                            fan_anchor=fan_anchor)


def _crossing(diag: np.ndarray) -> Optional[Tuple[int, int]]:
    """Indices ``p < q`` of two crossing diagonals (rows ``(i, k)``, ``i < k``), or None.

    Diagonals of a convex polygon cross iff their intervals interleave strictly
    (``a < c < b < d``).  Sorted by ``(i, -k)``, a set without crossing is laminar: each
    interval lies inside or after those still open, which a stack checks in O(d log d)
    time and O(d) memory.
    """
    order = np.lexsort((-diag[:, 1], diag[:, 0]))
    ends = diag[:, 1].tolist()
    starts = diag[:, 0].tolist()
    stack: List[int] = []
    for p in order.tolist():
        while stack and ends[stack[-1]] <= starts[p]:
            stack.pop()
        if stack and ends[p] > ends[stack[-1]]:
            return min(stack[-1], p), max(stack[-1], p)
        stack.append(p)
    return None


def _neighbours(tree: ConstructionTree) -> List[List[Tuple[int, int]]]:
    """For each triangle, its ``(neighbour, shared edge id)`` pairs."""
    nbrs = [[] for _ in range(len(tree.triangles))]
    for d, (t1, t2) in enumerate(tree.diagonal_triangles):
        nbrs[t1].append((t2, tree.n + d))
        nbrs[t2].append((t1, tree.n + d))
    return nbrs


def _bfs(nbrs, start: int):
    dist = {start: 0}
    prev = {start: None}
    queue = deque([start])
    while queue:
        t = queue.popleft()
        for u, _ in nbrs[t]:
            if u not in dist:
                dist[u] = dist[t] + 1
                prev[u] = t
                queue.append(u)
    return dist, prev


def _root(tree: ConstructionTree):
    """Root the tree at a central edge and order the triangles by level."""
    m = len(tree.triangles)
    nbrs = _neighbours(tree)
    if m == 1:
        root_edge, first = int(tree.triangle_edges[0, 0]), [0]
    else:
        dist, _ = _bfs(nbrs, 0)
        if len(dist) != m:
            raise FoldInputError('tree: the triangles do not form one connected tree')
        far = max(dist, key=dist.get)
        dist, prev = _bfs(nbrs, far)
        path = [max(dist, key=dist.get)]
        while prev[path[-1]] is not None:
            path.append(prev[path[-1]])
        t1, t2 = path[(len(path) - 1) // 2], path[(len(path) - 1) // 2 + 1]
        root_edge = next(e for u, e in nbrs[t1] if u == t2)
        first = [t1, t2]
    parent_edge = np.empty(m, dtype=int)
    parent_edge[first] = root_edge
    levels, seen, frontier = [], set(first), first
    while frontier:
        levels.append(np.array(frontier, dtype=int))
        nxt = []
        for t in frontier:
            for u, e in nbrs[t]:
                if u not in seen:
                    seen.add(u)
                    parent_edge[u] = e
                    nxt.append(u)
        frontier = nxt
    return int(root_edge), parent_edge, tuple(levels)


def _placement(tree: ConstructionTree, t: int) -> Tuple[int, int, int]:
    """Cyclic rotation ``(A, B, C)`` of triangle ``t`` with ``AB`` its parent edge."""
    i, j, k = (int(v) for v in tree.triangles[t])
    ends = set(tree.edge_endpoints(int(tree.parent_edge[t])))
    return next(rot for rot in ((i, j, k), (j, k, i), (k, i, j)) if {rot[0], rot[1]} == ends)
