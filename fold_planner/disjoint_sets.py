"""Disjoint sets (union-find with path halving): connected components of point and face
graphs (bounded links of a framework, a pattern's pieces and panels, spanning forests)."""

from typing import List


class DisjointSets:
    """The sets of ``0..n-1``, each alone at first."""

    def __init__(self, n: int) -> None:
        self._root: List[int] = list(range(n))

    def find(self, p: int) -> int:
        """The representative of ``p``'s set."""
        root = self._root
        while root[p] != p:
            root[p] = root[root[p]]
            p = root[p]
        return p

    def union(self, a: int, b: int) -> bool:
        """Join the sets of ``a`` and ``b``; False when they were one already."""
        ra, rb = self.find(a), self.find(b)
        self._root[ra] = rb
        return ra != rb
