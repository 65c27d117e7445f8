"""Configurations of a crease pattern: every interior vertex in its own DStretch, the shared
creases' fold angles solved to agree.

The unknowns are the diagonals of every interior vertex, stacked; each vertex keeps its
signs (its stratum).  The equations are one per shared crease (the fold angle seen from its
two ends agree) and one per driven crease (its fold angle is the goal's).  They are solved by
the package's Levenberg-Marquardt inside the polytope of all the vertices' DStretches
(:func:`~fold_planner.planning.fold_jacobian.least_squares`): every iterate is a valid
deformation of every vertex, so closure holds at every vertex at every step, exactly, and
the coupling residual is the only error, measured and reported.  A crease with no interior
vertex at either end (a hinge between boundary vertices) folds freely: its angle is given.
"""

from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import scipy.sparse

from fold_planner.errors import FoldInputError
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.planning.fold_jacobian import least_squares
from fold_planner.simplex.kinematics import CreaseAngles, wrap

from fold_planner.systems.vertex_fold import Deformations


@dataclass(frozen=True, eq=False)
class PatternState:
    """One configuration of a pattern.

    Attributes
    ----------
    diagonals : tuple of ndarray
        Per interior vertex, shape (n_v - 3,), rad.
    signs : tuple of ndarray
        Per interior vertex, shape (n_v - 2,), int8.
    fold_angles : ndarray, shape (E,)
        rad by FOLD edge, valley positive: each crease from the first interior vertex at it
        (or the given hinge angle); 0 for edges that do not fold.
    coupling_residual : float
        rad, the largest ``|rho_u - rho_v|`` over shared creases, measured.
    """

    diagonals: Tuple[np.ndarray, ...]
    signs: Tuple[np.ndarray, ...]
    fold_angles: np.ndarray
    coupling_residual: float


#: Relative size of a singular value of the equations' Jacobian that counts for its rank:
#: next to flat (fold angles of 1e-3 rad) a true null direction shows as about 1e-10.
RANK = 1e-6


class CoupledPattern:
    """The coupled system of a :class:`CreasePattern` (see the module docstring)."""

    def __init__(self, pattern: CreasePattern) -> None:
        self.pattern = pattern
        dofs = [v.fold.dof for v in pattern.vertices]
        self.offsets = np.concatenate([[0], np.cumsum(dofs)]).astype(int)
        blocks = [v.fold.stretch.matrix for v in pattern.vertices]
        self.a = scipy.sparse.block_diag([a for a, _ in blocks], format='csr') \
            if blocks else scipy.sparse.csr_matrix((0, 0))
        self.b = np.concatenate([b for _, b in blocks]) if blocks else np.zeros(0)
        #: (vertex index, crease index there) per FOLD edge seen by interior vertices
        self.seen: Dict[int, List[Tuple[int, int]]] = {}
        for k, v in enumerate(pattern.vertices):
            for i, e in enumerate(v.edges.tolist()):
                self.seen.setdefault(e, []).append((k, i))

    def split(self, x: np.ndarray) -> List[np.ndarray]:
        """Per-vertex diagonals from the stacked vector ``x``."""
        return [x[a:b] for a, b in zip(self.offsets[:-1], self.offsets[1:])]

    def centre(self) -> np.ndarray:
        """The stacked Chebyshev centres: interior for every vertex."""
        return np.concatenate([v.fold.stretch.chebyshev_center[0] if v.fold.dof else []
                               for v in self.pattern.vertices]) if self.pattern.vertices \
            else np.zeros(0)

    def _rows(self, driven: Dict[int, float]) -> Tuple[list, np.ndarray]:
        """Terms ``(row, vertex, crease, coefficient)`` and targets of the equations."""
        terms, targets = [], []
        for e in self.pattern.shared.tolist():
            (u, i), (v, j) = self.seen[e]
            terms += [(len(targets), u, i, 1.0), (len(targets), v, j, -1.0)]
            targets.append(0.0)
        for e, angle in driven.items():
            k, i = self.seen[e][0]
            terms.append((len(targets), k, i, 1.0))
            targets.append(angle)
        return terms, np.array(targets)

    def residual_function(self, signs: Sequence[np.ndarray], driven: Dict[int, float]):
        """``x -> (r, J)`` of the equations at stacked diagonals ``x`` with ``signs``."""
        terms, targets = self._rows(driven)
        rows = len(targets)
        per_vertex: Dict[int, List[Tuple[int, int, float]]] = {}
        for row, k, i, c in terms:
            per_vertex.setdefault(k, []).append((row, i, c))
        parts = []
        for k, items in per_vertex.items():
            fold = self.pattern.vertices[k].fold
            creases = sorted({i for _, i, _ in items})
            place = {i: q for q, i in enumerate(creases)}
            coefficient, row, col = zip(*((c, r, place[i]) for r, i, c in items))
            pick = scipy.sparse.csr_matrix((coefficient, (row, col)), shape=(rows, len(creases)))
            parts.append((k, CreaseAngles(fold, creases), pick))

        def residual(x: np.ndarray) -> Tuple[np.ndarray, scipy.sparse.csr_matrix]:
            value = np.zeros(rows)
            blocks = [scipy.sparse.csr_matrix((rows, int(d))) for d in np.diff(self.offsets)]
            for k, angles, pick in parts:
                beta = x[self.offsets[k]:self.offsets[k + 1]]
                rho, jac = angles.linearise(beta, signs[k])
                value += pick @ rho
                blocks[k] = pick @ jac
            jac = scipy.sparse.hstack(blocks, format='csr') if blocks else \
                scipy.sparse.csr_matrix((rows, 0))
            return wrap(value - targets), jac
        return residual

    def solve(self, start: np.ndarray, signs: Sequence[np.ndarray],
              driven: Optional[Dict[int, float]] = None) -> Tuple[np.ndarray, np.ndarray]:
        """Stacked diagonals meeting the couplings and ``driven`` (FOLD edge -> rad) from
        ``start`` in the strata ``signs``: ``(x, r)`` with ``r`` the equations' residuals
        (rad) at the end, which may be a local least-squares minimum."""
        driven = {} if driven is None else dict(driven)
        for e in driven:
            if e not in self.seen:
                raise FoldInputError(f'driven: edge {e} is no crease at an interior vertex')
        residual = self.residual_function(signs, driven)
        return least_squares(residual, np.asarray(start, dtype=float), self.a, self.b,
                             self.centre)

    def state(self, x: np.ndarray, signs: Sequence[np.ndarray],
              hinges: Optional[Dict[int, float]] = None) -> PatternState:
        """The configuration of stacked diagonals ``x`` and ``signs``: every vertex's fold
        angles by its own forward kinematics, the coupling residual measured."""
        rho = np.zeros(len(self.pattern.doc.edges_vertices))
        for e, angle in (hinges or {}).items():
            rho[e] = angle
        seen_from: Dict[int, List[float]] = {}
        betas = self.split(np.asarray(x, dtype=float))
        for k, v in enumerate(self.pattern.vertices):
            angles = Deformations(v.fold, betas[k], np.asarray(signs[k])).fold_angles
            for i, e in enumerate(v.edges.tolist()):
                seen_from.setdefault(e, []).append(float(angles[i]))
        worst = 0.0
        for e, values in seen_from.items():
            rho[e] = values[0]
            if len(values) == 2:
                worst = max(worst, abs(float(wrap(values[0] - values[1]))))
        return PatternState(tuple(betas), tuple(np.asarray(s, dtype=np.int8) for s in signs),
                            rho, worst)

    def hinges(self) -> np.ndarray:
        """Creases with no interior vertex at either end (they fold freely), FOLD edges."""
        return np.array([e for e in self.pattern.creases.tolist() if e not in self.seen],
                        dtype=int)

    def freedom(self, state: PatternState) -> int:
        """Degrees of freedom at ``state``: the parameters of every vertex less the rank of
        the shared creases' equations there (singular values above ``RANK`` of the
        largest), plus the free hinges."""
        x = np.concatenate(state.diagonals) if state.diagonals else np.zeros(0)
        jac = self.residual_function(state.signs, {})(x)[1].toarray()
        rank = 0
        if jac.size:
            values = np.linalg.svd(jac, compute_uv=False)
            rank = int(np.sum(values > RANK * values[0])) if values[0] > 0 else 0
        return int(len(x)) - rank + len(self.hinges())
