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
"""

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

#: Damping of the normal equations, relative to their largest diagonal entry: directions
#: the equations do not see stay put.
NEWTON_DAMPING = 1e-12
#: Most unknowns whose steps are solved dense (sparse factorisations cost more below).
DENSE_STEP = 250


def gauss_newton_step(jac, r: np.ndarray, held=None) -> np.ndarray:
    """The step (d,) from the Jacobian ``jac`` (m, d; dense or scipy.sparse) and residuals
    ``r`` (m,), in the faces ``held`` (k, d; scipy.sparse or None): dense up to
    ``DENSE_STEP`` unknowns, else by sparse LU; NaN when the factorisation fails."""
    count = 0 if held is None else held.shape[0]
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
