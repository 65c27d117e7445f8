"""Gauss-Newton steps of the coupled solve
(:meth:`~fold_planner.patterns.coupled.CoupledPattern.solve`): the damped normal equations
``(J^T J + mu I) s = -J^T r``, with the faces of DStretch the point is on held.

A point with flat triangles (a crease held at 0 keeps its two neighbours in one plane with
it) lies on faces of its vertex's DStretch, where a free step would leave the polytope and
the fold angles go like the square root of the slack.  Along those faces the fold angles
are smooth, so the step is taken in them: ``H s = 0`` for the rows ``H`` of the faces held,
by the KKT system ``[[J^T J + mu I, H^T], [H, -mu I]]`` (the small ``-mu I`` keeps it regular
when rows of ``H`` depend on one another; the rows are scaled to the size of ``J^T J``
first, so that it holds them at any scale), then projected on ``H s = 0`` exactly.

A Jacobian of fixed sparsity (the coupled solve's) may come with its
:class:`BandedNormal`: the columns renumbered once by reverse Cuthill-McKee, the normal
matrix is assembled straight into LAPACK's band form and factorised by banded Cholesky,
several times cheaper than a general sparse LU for a tessellation's narrow band.
"""

from typing import Optional

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg
from scipy.sparse.csgraph import reverse_cuthill_mckee

#: Damping of the normal equations, relative to their largest diagonal entry: directions
#: the equations do not see stay put.
NEWTON_DAMPING = 1e-12
#: Most unknowns whose steps are solved dense (sparse factorisations cost more below).
DENSE_STEP = 250
#: Most ``n b^2`` (unknowns times squared bandwidth) solved in band form.
BAND_WORK = 4e6


class BandedNormal:
    """The normal equations ``(J^T J + mu I) s = -J^T r`` in band form for Jacobians ``J``
    of one sparsity (CSR ``indices`` and ``indptr``, ``shape`` (m, d)).

    Attributes
    ----------
    usable : bool
        Whether the band is narrow enough to pay (``d b^2 <= BAND_WORK``).
    """

    def __init__(self, indices: np.ndarray, indptr: np.ndarray, shape) -> None:
        m, d = shape
        ones = scipy.sparse.csr_matrix((np.ones(len(indices)), indices, indptr), shape=shape)
        self._order = reverse_cuthill_mckee((ones.T @ ones).tocsr(), symmetric_mode=True)
        rank = np.empty(d, dtype=int)
        rank[self._order] = np.arange(d)
        counts = np.diff(indptr)
        self._row = np.repeat(np.arange(m), counts)           # the row of every entry
        reps = counts[self._row]
        p = np.repeat(np.arange(len(indices)), reps)          # every pair of one row's entries
        q = np.repeat(indptr[self._row], reps) + np.arange(len(p)) - np.repeat(
            np.cumsum(reps) - reps, reps)
        hi, lo = rank[indices[p]], rank[indices[q]]
        keep = hi >= lo                                       # the lower triangle
        self._p, self._q = p[keep], q[keep]
        self._band = int(np.max(hi[keep] - lo[keep], initial=0))
        self._place = (hi[keep] - lo[keep]) * d + lo[keep]    # ab[i - j, j] = N[i, j]
        self._indices, self._d = indices, d
        self.usable = d * self._band ** 2 <= BAND_WORK

    def step(self, data: np.ndarray, r: np.ndarray) -> Optional[np.ndarray]:
        """The step (d,) for the Jacobian entries ``data`` and residuals ``r`` (m,), or None
        when the damped normal matrix is not positive definite in floating point."""
        ab = np.bincount(self._place, data[self._p] * data[self._q],
                         minlength=(self._band + 1) * self._d).reshape(self._band + 1, -1)
        ab[0] += _damping(ab[0])
        rhs = -np.bincount(self._indices, data * r[self._row], minlength=self._d)
        try:
            solved = scipy.linalg.solveh_banded(ab, rhs[self._order], lower=True,
                                                check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return None
        step = np.empty(self._d)
        step[self._order] = solved
        return step


def gauss_newton_step(jac, r: np.ndarray, held=None,
                      banded: Optional[BandedNormal] = None) -> np.ndarray:
    """The step (d,) from the Jacobian ``jac`` (m, d; dense or scipy.sparse) and residuals
    ``r`` (m,), in the faces ``held`` (k, d; scipy.sparse or None): dense up to
    ``DENSE_STEP`` unknowns, else in band form when ``banded`` (``jac``'s sparsity, CSR)
    is usable, else by sparse LU; NaN when the factorisation fails."""
    count = 0 if held is None else held.shape[0]
    if not count and banded is not None and banded.usable and jac.shape[1] > DENSE_STEP:
        step = banded.step(jac.data, r)
        if step is not None:
            return step
    if jac.shape[1] <= DENSE_STEP:
        dense = jac if isinstance(jac, np.ndarray) else jac.toarray()
        normal = dense.T @ dense
        mu = _damping(np.diag(normal))
        normal[np.diag_indices_from(normal)] += mu
        if count:
            rows = _scaled(held, np.max(np.diag(normal))).toarray()
            return _dense_held(normal, -(dense.T @ r), rows, mu)
        try:
            factor = scipy.linalg.cho_factor(normal, check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            return np.full(jac.shape[1], np.nan)
        return scipy.linalg.cho_solve(factor, -(dense.T @ r), check_finite=False)
    jac = scipy.sparse.csr_matrix(jac)
    normal = (jac.T @ jac).tocsc()
    mu = _damping(normal.diagonal())
    system = normal + mu * scipy.sparse.identity(normal.shape[0], format='csc')
    rhs = -(jac.T @ r)
    if count:
        held = _scaled(held, normal.diagonal().max())
        system = scipy.sparse.bmat([[system, held.T], [held, -mu * scipy.sparse.identity(
            count)]], format='csc')
        rhs = np.concatenate([rhs, np.zeros(count)])
    try:
        lu = scipy.sparse.linalg.splu(system.tocsc())
    except RuntimeError:
        return np.full(jac.shape[1], np.nan)
    step = lu.solve(rhs)[:jac.shape[1]]
    return _in_faces(step, held.toarray()) if count else step


def _scaled(held, size: float):
    """The rows of ``held`` (scipy.sparse) scaled to norm ``size`` (the normal matrix's
    largest diagonal entry), so that ``-mu I`` holds them as tightly at any scale of ``J``
    (the faces and the step in them do not change)."""
    held = scipy.sparse.csr_matrix(held)
    norms = np.sqrt(np.asarray(held.multiply(held).sum(axis=1)).ravel())
    return scipy.sparse.diags(max(float(size), 1e-300) / np.maximum(norms, 1e-300)) @ held


def _damping(diagonal: np.ndarray) -> float:
    """``mu``: ``NEWTON_DAMPING`` of the largest diagonal entry (at least 1e-300)."""
    return NEWTON_DAMPING * max(float(np.max(diagonal, initial=0.0)), 1e-300)


def _dense_held(normal: np.ndarray, rhs: np.ndarray, held: np.ndarray,
                mu: float) -> np.ndarray:
    """The dense KKT step of the module docstring."""
    count, size = held.shape
    kkt = np.block([[normal, held.T], [held, -mu * np.eye(count)]])
    if not np.any(rhs):          # nothing to correct (no equation sees these unknowns)
        return np.zeros(size)
    try:
        step = scipy.linalg.solve(kkt, np.concatenate([rhs, np.zeros(count)]),
                                  check_finite=False)[:size]
    except (np.linalg.LinAlgError, ValueError):
        return np.full(size, np.nan)
    return _in_faces(step, held)


def _in_faces(step: np.ndarray, held: np.ndarray) -> np.ndarray:
    """``step`` (d,) projected on ``held @ s = 0`` (``held`` (k, d) dense): the KKT
    system's ``-mu I`` leaves ``held @ step`` at ``mu`` times its multipliers."""
    return step - held.T @ np.linalg.lstsq(held @ held.T, held @ step, rcond=None)[0]
