"""Fold angles of chosen creases of many single-vertex folds at once, with their sparse
Jacobian in the stacked diagonals.

The per-vertex incidence tables of :class:`~fold_planner.simplex.kinematics.CreaseAngles`
(which tree triangles meet each wanted crease, at which corner, through which edges) are
concatenated once, so that one evaluation is a single numpy pass over the triangles of every
vertex: the same formulas, and the same values, as each vertex's own ``linearise``, without
a Python loop over the vertices.
"""

from functools import cached_property
from typing import Dict, Sequence, Tuple

import numpy as np
import scipy.sparse

from fold_planner.simplex.kinematics import CreaseAngles, wrap
from fold_planner.systems.vertex_fold import SingleVertexFold

__all__ = ['PickedJacobian', 'StackedAngles']


class StackedAngles:
    """Fold angles of ``wanted`` creases of ``folds`` from stacked diagonals and signs.

    Parameters
    ----------
    folds : sequence of SingleVertexFold
        The vertices; vertex ``k`` has diagonals ``x[dofs[k]:dofs[k + 1]]`` of the stacked
        vector and signs ``s[tris[k]:tris[k + 1]]``, in this order.
    wanted : sequence of (vertex, crease)
        The creases whose fold angles are wanted.

    Attributes
    ----------
    index : dict
        ``(vertex, crease) -> row`` of the outputs.
    """

    def __init__(self, folds: Sequence[SingleVertexFold],
                 wanted: Sequence[Tuple[int, int]]) -> None:
        by_vertex: Dict[int, list] = {}
        for k, i in wanted:
            by_vertex.setdefault(int(k), []).append(int(i))
        dofs = np.concatenate([[0], np.cumsum([f.dof for f in folds])]).astype(int)
        tris = np.concatenate([[0], np.cumsum([f.n - 2 for f in folds])]).astype(int)
        edges = np.concatenate([[0], np.cumsum([2 * f.n - 3 for f in folds])]).astype(int)
        self.dof = int(dofs[-1])
        self.index: Dict[Tuple[int, int], int] = {}
        parts, alike = [], {}                # a tessellation's alike vertices share tables
        for k in sorted(by_vertex):
            creases = sorted(set(by_vertex[k]))
            key = (folds[k], tuple(creases))
            if key not in alike:
                alike[key] = CreaseAngles(folds[k], creases)
            parts.append((k, alike[key]))
            self.index.update({(k, i): len(self.index) + q for q, i in enumerate(creases)})
        self._template = np.concatenate([np.concatenate([f.stretch.sides,
                                                         np.zeros(f.dof)]) for f in folds]) \
            if folds else np.zeros(0)
        self._free = np.concatenate([edges[k] + folds[k].n + np.arange(folds[k].dof)
                                     for k in range(len(folds))]).astype(int) \
            if folds else np.zeros(0, dtype=int)
        self._concatenate(parts, dofs, tris, edges)

    def _concatenate(self, parts, dofs: np.ndarray, tris: np.ndarray,
                     edges: np.ndarray) -> None:
        """The global incidence tables of every vertex's ``CreaseAngles`` arrays."""
        rows = triangles = incidences = 0
        table: Dict[str, list] = {name: [] for name in (
            'edges', 'local', 'pos', 'tri', 'row', 'starts', 'diag', 'cols')}
        for k, angles in parts:
            own = angles.table()
            shift = {'edges': edges[k], 'local': triangles, 'tri': tris[k], 'row': rows,
                     'starts': incidences, 'cols': dofs[k]}
            for name, value in own.items():
                table[name].append(value + shift[name] if name in shift else value)
            rows += len(angles.creases)
            triangles += len(own['edges'])
            incidences += len(own['row'])
        empty = {'edges': np.zeros((0, 3), int), 'diag': np.zeros((0, 3), bool),
                 'cols': np.zeros((0, 3), int)}
        for name, chunks in table.items():
            value = np.concatenate(chunks) if chunks else empty.get(name, np.zeros(0, int))
            setattr(self, '_' + name, value)
        self.rows = rows

    def _sides(self, x: np.ndarray) -> np.ndarray:
        """Sides of every wanted triangle, (T, 3), rad."""
        lengths = self._template.copy()
        lengths[self._free] = x
        return lengths[self._edges]

    def fold_angles(self, x: np.ndarray, signs: np.ndarray) -> np.ndarray:
        """Fold angles (rows,) rad in ``(-pi, pi]`` at stacked diagonals and signs."""
        sides = self._sides(np.asarray(x, dtype=float))
        return self._total(CreaseAngles.corner_angles(sides), signs)[0]

    def _total(self, angles: np.ndarray, signs: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Fold angles from the triangles' corner angles (T, 3), and the incidences' signs."""
        sign = np.asarray(signs, dtype=float)[self._tri]
        total = np.add.reduceat(sign * angles[self._local, self._pos], self._starts) \
            if self.rows else np.zeros(0)
        return wrap(np.pi - total), sign

    def linearise(self, x: np.ndarray, signs: np.ndarray, dense: bool = False):
        """Fold angles (rows,) rad in ``(-pi, pi]`` and their Jacobian (rows, dof) in the
        stacked diagonals ``x`` (dof,) with stacked ``signs`` (a scipy.sparse.csr_matrix,
        or an ndarray when ``dense``); derivatives through singular triangles are 0, as in
        :meth:`CreaseAngles.linearise`."""
        rho, values = self.partials(x, signs)
        rows, cols = self.entries
        if dense:
            jac = np.zeros((self.rows, self.dof))
            np.add.at(jac, (rows, cols), values)
            return rho, jac
        return rho, scipy.sparse.csr_matrix((values, (rows, cols)), shape=(self.rows, self.dof))

    def partials(self, x: np.ndarray, signs: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Fold angles (rows,) rad and the Jacobian's entries (K,) at :attr:`entries`."""
        sides = self._sides(np.asarray(x, dtype=float))
        angles = CreaseAngles.corner_angles(sides)
        rho, sign = self._total(angles, signs)
        partial = CreaseAngles.corner_partials(sides, angles)[self._local, self._pos]   # (K, 3)
        return rho, (-sign[:, None] * partial)[self._diag]

    @cached_property
    def entries(self) -> Tuple[np.ndarray, np.ndarray]:
        """Rows and columns (K,) of the Jacobian's entries (repeated ones add up)."""
        return np.broadcast_to(self._row[:, None], self._diag.shape)[self._diag], \
            self._cols[self._diag]

    def picked(self, pick: scipy.sparse.csr_matrix) -> 'PickedJacobian':
        """The assembly of ``pick @ J`` (m, dof) from :meth:`partials`' entries."""
        return PickedJacobian(pick, *self.entries, self.dof)


class PickedJacobian:
    """``pick @ J`` (m, dof) for a Jacobian ``J`` (R, dof) whose entries sit at fixed
    ``rows`` and ``cols`` (K,): the products' places in the result are found once, so
    each assembly is one weighted ``bincount`` into a CSR matrix of fixed structure.

    Attributes
    ----------
    indices, indptr : ndarray
        That structure (CSR, column indices sorted in each row).
    shape : tuple
        ``(m, dof)``.
    """

    def __init__(self, pick: scipy.sparse.csr_matrix, rows: np.ndarray, cols: np.ndarray,
                 dof: int) -> None:
        count, m = len(rows), pick.shape[0]
        spread = scipy.sparse.csr_matrix((np.ones(count), (rows, np.arange(count))),
                                         shape=(pick.shape[1], count))
        terms = (pick @ spread).tocoo()                 # (equation, entry, coefficient)
        code = terms.row.astype(np.int64) * dof + cols[terms.col]
        unique, self._place = np.unique(code, return_inverse=True)
        self._entry, self._coefficient = terms.col, terms.data
        row, self.indices = np.divmod(unique, dof)
        self.indptr = np.searchsorted(row, np.arange(m + 1))
        self.shape = (m, dof)

    def __call__(self, values: np.ndarray) -> scipy.sparse.csr_matrix:
        """``pick @ J`` for the entries ``values`` (K,) of ``J``."""
        data = np.bincount(self._place.ravel(), self._coefficient * values[self._entry],
                           minlength=len(self.indices))
        return scipy.sparse.csr_matrix((data, self.indices, self.indptr), shape=self.shape)
