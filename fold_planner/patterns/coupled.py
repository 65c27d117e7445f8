"""Configurations of a crease pattern: every interior vertex in its own DStretch, the shared
creases' fold angles solved to agree.

The unknowns are the diagonals of every interior vertex, stacked; each vertex keeps its
signs (its stratum).  The equations are one per shared crease (the fold angle seen from its
two ends agree) and one per driven crease (its fold angle is the goal's), evaluated for every
vertex at once (:class:`~fold_planner.patterns.stacked_angles.StackedAngles`).  They are
solved by Gauss-Newton while its iterates stay strictly inside every DStretch, else by the
package's Levenberg-Marquardt inside the polytope of all the vertices' DStretches
(:func:`~fold_planner.planning.fold_jacobian.least_squares`): every iterate is a valid
deformation of every vertex, so closure holds at every vertex at every step, exactly, and
the coupling residual is the only error, measured and reported.  A crease with no interior
vertex at either end (a hinge between boundary vertices) folds freely: its angle is given.
"""

from dataclasses import dataclass
from functools import cached_property
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import scipy.sparse

from fold_planner.errors import FoldInputError
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.gauss_newton import BandedNormal, DENSE_STEP, gauss_newton_step
from fold_planner.patterns.stacked_angles import PickedJacobian, StackedAngles
from fold_planner.planning.fold_jacobian import least_squares, ON_FACE
from fold_planner.simplex.kinematics import wrap
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import IK_TOLERANCE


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
    system : CoupledPattern
        The system whose vertex trees (charts) the diagonals and signs are in: the one that
        made the state, or one re-charted for it
        (:func:`~fold_planner.patterns.pattern_charts.recharted`).
    """

    diagonals: Tuple[np.ndarray, ...]
    signs: Tuple[np.ndarray, ...]
    fold_angles: np.ndarray
    coupling_residual: float
    system: 'CoupledPattern'

    @property
    def stacked(self) -> np.ndarray:
        """The diagonals of every vertex in turn, shape (D,), rad."""
        return np.concatenate(self.diagonals) if self.diagonals else np.zeros(0)


#: Gauss-Newton steps of a solve before the constrained solver takes over, and the residual
#: (rad) they must reach.
NEWTON_ITERATIONS, NEWTON_TOLERANCE = 8, 1e-13
#: Iterations of the constrained solver that must halve its cost (else it gives up: on a
#: 6x6 waterbomb tessellation's plan 9 of its 15 solves ended at 1e-3 to 3e-2 rad after 60,
#: and a bounded step took over).
PATIENCE = 10
#: Residual (rad) below which Gauss-Newton that stops improving has met rounding: done.
NEWTON_FLOOR = 1e-11
#: Tolerances (rad) a pattern's equations may be given.
TOLERANCE_RANGE = (1e-12, 1e-3)

#: Relative size of a singular value of the equations' Jacobian that counts for its rank:
#: next to flat (fold angles of 1e-3 rad) a true null direction shows as about 1e-10.
RANK = 1e-6


class _Equations:
    """The equations of a set of driven creases: the stacked angles they take their terms
    from and the matrix picking those (rows: the shared creases, then the driven), with
    the sparse Jacobian's assembly and its normal equations in band form made once."""

    def __init__(self, angles: StackedAngles, pick: scipy.sparse.csr_matrix) -> None:
        self.angles, self.pick = angles, pick

    @cached_property
    def assembly(self) -> PickedJacobian:
        """The fixed-structure assembly of ``pick @ J``."""
        return self.angles.picked(self.pick)

    @cached_property
    def banded(self) -> BandedNormal:
        """Its normal equations in band form."""
        assemble = self.assembly
        return BandedNormal(assemble.indices, assemble.indptr, assemble.shape)


def numerical_rank(values: np.ndarray) -> int:
    """The rank of a matrix from its singular values (or a pivoted QR's diagonal), largest
    first: those above ``RANK`` of the largest."""
    values = np.abs(np.asarray(values, dtype=float))
    return int(np.sum(values > RANK * values[0])) if values.size and values[0] > 0 else 0


class CoupledPattern:
    """The coupled system of a :class:`CreasePattern` (see the module docstring).

    Parameters
    ----------
    pattern : CreasePattern
    tolerance : float
        rad: the largest residual of the equations a configuration may keep
        (``IK_TOLERANCE`` by default).  A pattern whose coordinates were rounded (an SVG
        import) has no exact rigid motion; raise it to about that rounding, and the
        residual stays measured and reported.
    """

    def __init__(self, pattern: CreasePattern, tolerance: float = IK_TOLERANCE) -> None:
        if not TOLERANCE_RANGE[0] <= tolerance <= TOLERANCE_RANGE[1]:
            raise FoldInputError(f'tolerance: {tolerance!r} rad is not in '
                                 f'[{TOLERANCE_RANGE[0]:g}, {TOLERANCE_RANGE[1]:g}]')
        self.pattern, self.tolerance = pattern, float(tolerance)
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
        self._stacked: Dict[frozenset, StackedAngles] = {}
        self._systems: Dict[tuple, _Equations] = {}
        self._every = [(k, i) for k, v in enumerate(pattern.vertices) for i in range(v.fold.n)]
        at = {pair: q for q, pair in enumerate(self._every)}    # (vertex, crease) -> column
        self._edges = np.array(list(self.seen), dtype=int)
        self._first = np.array([at[seen[0]] for seen in self.seen.values()], dtype=int)
        both = [seen for seen in self.seen.values() if len(seen) == 2]
        self._ends = np.array([[at[a], at[b]] for a, b in both], dtype=int).reshape(-1, 2)

    @cached_property
    def owners(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The vertex (index into ``pattern.vertices``) of every stacked diagonal (D,), of
        every row of the stacked DStretch inequalities ``a x <= b`` (K,), and of every
        vertex's creases in turn (sum of n,), with those creases' FOLD edges."""
        vertices = self.pattern.vertices
        count = np.arange(len(vertices))
        edges = np.concatenate([v.edges for v in vertices]) if vertices else np.zeros(0, int)
        return (np.repeat(count, np.diff(self.offsets)),
                np.repeat(count, [v.fold.stretch.matrix[0].shape[0] for v in vertices]),
                np.repeat(count, [v.fold.n for v in vertices]), edges.astype(int))

    @property
    def floor(self) -> float:
        """rad: a residual the solve reaches at rounding (``NEWTON_FLOOR`` or a tenth of the
        tolerance)."""
        return max(NEWTON_FLOOR, 0.1 * self.tolerance)

    @cached_property
    def flat(self) -> PatternState:
        """The flat pattern as a state: every vertex at its exact flat deformation."""
        once = {fold: fold.flat() for fold in self._groups}       # alike vertices: once
        flats = [once[v.fold] for v in self.pattern.vertices]
        return PatternState(tuple(f.diagonals.copy() for f in flats),
                            tuple(f.signs.copy() for f in flats),
                            np.zeros(len(self.pattern.doc.edges_vertices)), 0.0, self)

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

    def _angles(self, wanted: frozenset) -> StackedAngles:
        """The stacked fold angles of ``wanted`` (vertex, crease) pairs (kept per set)."""
        angles = self._stacked.get(wanted)
        if angles is None:
            angles = StackedAngles([v.fold for v in self.pattern.vertices], sorted(wanted))
            self._stacked[wanted] = angles
        return angles

    def _equations(self, driven: Tuple[int, ...]) -> '_Equations':
        """The equations of the shared creases, then the ``driven`` FOLD edges (kept per
        driven set)."""
        if driven not in self._systems:
            terms, targets = self._rows(dict.fromkeys(driven, 0.0))
            angles = self._angles(frozenset((k, i) for _, k, i, _ in terms))
            coefficient, row, col = zip(*((c, r, angles.index[(k, i)])
                                          for r, k, i, c in terms)) if terms else ((), (), ())
            self._systems[driven] = _Equations(angles, scipy.sparse.csr_matrix(
                (coefficient, (row, col)), shape=(len(targets), angles.rows)))
        return self._systems[driven]

    def residual_function(self, signs: Sequence[np.ndarray], driven: Dict[int, float],
                          dense: bool = False):
        """``x -> (r, J)`` of the equations at stacked diagonals ``x`` with ``signs`` (J
        scipy.sparse, or an ndarray when ``dense``)."""
        equations = self._equations(tuple(driven))
        angles, pick = equations.angles, equations.pick
        targets = np.concatenate([np.zeros(len(self.pattern.shared)),
                                  np.array(list(driven.values()), dtype=float)])
        stacked = np.concatenate(signs) if len(signs) else np.zeros(0)

        if dense:
            def residual(x: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
                rho, jac = angles.linearise(x, stacked, dense)
                return wrap(pick @ rho - targets), pick @ jac
            return residual
        assemble = equations.assembly

        def sparse(x: np.ndarray) -> Tuple[np.ndarray, scipy.sparse.csr_matrix]:
            rho, values = angles.partials(x, stacked)
            return wrap(pick @ rho - targets), assemble(values)
        return sparse

    def solve(self, start: np.ndarray, signs: Sequence[np.ndarray],
              driven: Optional[Dict[int, float]] = None,
              guess: Optional[np.ndarray] = None) -> Tuple[np.ndarray, np.ndarray]:
        """Stacked diagonals meeting the couplings and ``driven`` (FOLD edge -> rad) from
        ``start`` in the strata ``signs``: ``(x, r)`` with ``r`` the equations' residuals
        (rad) at the end, which may be a local least-squares minimum.

        From ``guess`` (a predicted point, e.g. extrapolated along a path) or ``start``,
        Gauss-Newton steps that stay inside every DStretch are tried first
        (:meth:`_newton`); the constrained solver of the package finishes when they do not
        converge, and Gauss-Newton polishes its answer when it can."""
        driven = {} if driven is None else dict(driven)
        start = np.asarray(start, dtype=float)
        x, r = self.newton(start, signs, driven, guess)
        if r is not None:
            return x, r
        x, r = least_squares(self.residual_function(signs, driven), start, self.a, self.b,
                             self.centre, PATIENCE)
        if np.max(np.abs(r), initial=0.0) > self.floor:           # polish where it can
            polished, finer = self.newton(x, signs, driven)
            if finer is not None and np.max(np.abs(finer)) < np.max(np.abs(r)):
                return polished, finer
        return x, r

    def newton(self, start: np.ndarray, signs: Sequence[np.ndarray], driven: Dict[int, float],
               guess: Optional[np.ndarray] = None) -> Tuple[np.ndarray, Optional[np.ndarray]]:
        """Gauss-Newton alone (:meth:`_newton`) from ``guess``, then from ``start``:
        ``(x, r)``, ``r`` None when neither converged."""
        for e in driven:
            if e not in self.seen:
                raise FoldInputError(f'driven: edge {e} is no crease at an interior vertex')
        start = np.asarray(start, dtype=float)
        dense = len(start) <= DENSE_STEP
        quick = self.residual_function(signs, driven, dense=dense)
        banded = None if dense else self._equations(tuple(driven)).banded
        x, r = start, None
        for point in ([] if guess is None else [guess]) + [start]:
            x, r = self._newton(quick, np.asarray(point, dtype=float), banded)
            if r is not None:
                break
        return x, r

    def _newton(self, residual, x: np.ndarray, banded: Optional[BandedNormal] = None):
        """Gauss-Newton (:func:`~fold_planner.patterns.gauss_newton.gauss_newton_step`)
        from ``x`` while every iterate stays inside every DStretch, on the faces ``x`` is on
        (its flat triangles stay flat) and strictly inside the others: ``(x, r)`` once
        converged (to ``NEWTON_TOLERANCE``, or stalled below ``NEWTON_FLOOR`` or a tenth of
        the tolerance: rounding, or the least residual of a pattern that only nearly folds),
        else ``(x, None)``."""
        if not len(x):
            return x, None
        on = self.b - self.a @ x <= ON_FACE
        held = self.a[np.flatnonzero(on)]
        r, jac = residual(x)
        size = before = np.max(np.abs(r), initial=0.0)
        for _ in range(NEWTON_ITERATIONS):
            if size <= NEWTON_TOLERANCE or (size <= self.floor and size > 0.5 * before):
                return x, r
            x = x + gauss_newton_step(jac, r, held, banded)
            slack = self.b - self.a @ x
            if not np.all(np.isfinite(x)) or np.any(np.where(on, slack < -ON_FACE,
                                                             slack <= ON_FACE)):
                return x, None
            r, jac = residual(x)
            before, size = size, np.max(np.abs(r), initial=0.0)
        return x, (r if size <= self.floor else None)

    def state(self, x: np.ndarray, signs: Sequence[np.ndarray],
              hinges: Optional[Dict[int, float]] = None) -> PatternState:
        """The configuration of stacked diagonals ``x`` and ``signs``: every vertex's fold
        angles by its own forward kinematics, the coupling residual measured."""
        return self.states(np.asarray(x, dtype=float)[None], signs, [hinges or {}])[0]

    def states(self, xs: np.ndarray, signs: Sequence[np.ndarray],
               hinges: Sequence[Dict[int, float]]) -> List[PatternState]:
        """:meth:`state` of every row of ``xs`` (N, D), all in the strata ``signs``, with
        the hinge angles ``hinges[n]`` (FOLD edge -> rad): one batched forward kinematics
        per distinct vertex."""
        count = len(xs)
        angles: List[Optional[np.ndarray]] = [None] * len(self.pattern.vertices)
        for fold, group in self._groups.items():
            rows = np.concatenate([xs[:, self.offsets[k]:self.offsets[k + 1]] for k in group])
            strata = np.repeat(np.array([signs[k] for k in group]), count, axis=0)
            rho = Deformations(fold, rows, strata).fold_angles.reshape(len(group), count, -1)
            for k, values in zip(group, rho):
                angles[k] = values
        values = np.concatenate(angles, axis=1) if angles else np.zeros((count, 0))
        return self._states(xs, signs, hinges, values)

    @cached_property
    def _groups(self) -> Dict[SingleVertexFold, List[int]]:
        """The vertices sharing each SingleVertexFold (a tessellation's alike vertices):
        one batched forward kinematics each."""
        groups: Dict[SingleVertexFold, List[int]] = {}
        for k, v in enumerate(self.pattern.vertices):
            groups.setdefault(v.fold, []).append(k)
        return groups

    def quick_state(self, x: np.ndarray, signs: Sequence[np.ndarray],
                    hinges: Optional[Dict[int, float]] = None) -> PatternState:
        """:meth:`state` with the fold angles of the solver's own formulas (the corner
        angles of the tree triangles, :class:`StackedAngles`): no placement in 3D.  Signs
        must not be 0."""
        stacked, order = self._every_angle
        rho = stacked.fold_angles(np.asarray(x, dtype=float), np.concatenate(signs)
                                  if len(signs) else np.zeros(0))
        return self._states(np.asarray(x, dtype=float)[None], signs, [hinges or {}],
                            rho[None, order])[0]

    def angles_of(self, edges: Sequence[int]) -> Tuple[StackedAngles, np.ndarray]:
        """The stacked angles of FOLD ``edges`` (creases of interior vertices, each seen
        from its first vertex) and their rows in the order of ``edges``."""
        pairs = [self.seen[e][0] for e in edges]
        stacked = self._angles(frozenset(pairs))
        return stacked, np.array([stacked.index[p] for p in pairs], dtype=int)

    @cached_property
    def _every_angle(self) -> Tuple[StackedAngles, np.ndarray]:
        """The stacked angles of every crease of every vertex, and their rows in the order
        of the vertices' creases in turn."""
        stacked = self._angles(frozenset(self._every))
        return stacked, np.array([stacked.index[pair] for pair in self._every], dtype=int)

    def _states(self, xs: np.ndarray, signs: Sequence[np.ndarray],
                hinges: Sequence[Dict[int, float]], values: np.ndarray) -> List[PatternState]:
        """States from the fold angles (N, sum of n) of every vertex's creases in turn."""
        rho = np.zeros((len(xs), len(self.pattern.doc.edges_vertices)))
        rho[:, self._edges] = values[:, self._first]
        worst = np.abs(wrap(values[:, self._ends[:, 0]] - values[:, self._ends[:, 1]])) \
            .max(axis=1, initial=0.0)
        for row, given in zip(rho, hinges):
            for e, value in given.items():
                row[e] = value
        strata = tuple(np.asarray(s, dtype=np.int8) for s in signs)
        return [PatternState(tuple(self.split(x)), strata, r, float(w), self)
                for x, r, w in zip(xs, rho, worst)]

    def hinges(self) -> np.ndarray:
        """Creases with no interior vertex at either end (they fold freely), FOLD edges."""
        return np.array([e for e in self.pattern.creases.tolist() if e not in self.seen],
                        dtype=int)

    def freedom(self, state: PatternState) -> int:
        """Degrees of freedom at ``state``: the parameters of every vertex less the rank of
        the shared creases' equations there (:func:`numerical_rank`), plus the free
        hinges."""
        x = state.stacked
        jac = self.residual_function(state.signs, {})(x)[1].toarray()
        rank = numerical_rank(np.linalg.svd(jac, compute_uv=False)) if jac.size else 0
        return int(len(x)) - rank + len(self.hinges())

    def motions(self, x: np.ndarray, signs: Sequence[np.ndarray]) -> np.ndarray:
        """An orthonormal basis (D, d) of the null space of the shared creases' equations at
        stacked diagonals ``x`` with ``signs``: the first-order motions of the vertices'
        parameters (``d`` as :meth:`freedom` counts it, less the hinges)."""
        jac = self.residual_function(signs, {})(x)[1].toarray()
        if not jac.size:
            return np.eye(len(x))
        _, values, vt = np.linalg.svd(jac)
        return vt[numerical_rank(values):].T
