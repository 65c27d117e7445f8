"""The least-squares solver in DStretch that fold-angle goals use.

Residuals are fold angles of chosen creases (:class:`fold_planner.simplex.kinematics.CreaseAngles`,
exact Jacobian, sparse), the constraints the polytope ``{x : a x <= b}`` (sparse).  Steps
are Levenberg-Marquardt (or Newton) steps computed on the faces the point is on, from a
sparse KKT system over the coordinates the residuals use and those tied to them through
those faces, so that memory and time per step stay O(n) for a tree of n triangles.
"""

from functools import partial
from typing import Callable, Optional, Tuple
import warnings

import numpy as np
import scipy.linalg
import scipy.sparse
from scipy.sparse.csgraph import connected_components
import scipy.sparse.linalg

from fold_planner import budget
from fold_planner.simplex.polytope import largest_ball
from fold_planner.tolerances import SNAP

#: A point with a triangle's half slack up to twice ``SNAP`` lies on a face.
ON_FACE = 2 * SNAP
#: Residual (rad) at which a local solve stops.
_CONVERGED = 1e-13
#: Iterations of one local solve.
_ITERATIONS = 60
#: A step leaves a face when its outward rate exceeds this fraction of its length.
_LEAVE = 1e-12
#: Outward rate (fraction of the step length) tolerated on a face a step is projected on.
_HELD = 1e-9
#: Fractions of the way to an interior point tried to escape from a face (see least_squares).
_ESCAPES = (1e-2, 1e-4, 1e-6, 1e-8)
#: Most repetitions of a step that beat its model.
_EXTRAPOLATIONS = 8
#: Levenberg-Marquardt damping: first, smallest and largest (then the solve stops).
_DAMPING = (1e-4, 1e-14, 1e8)
#: Regularisation of the face rows (unit norm) in a step's KKT system, and the refinements
#: that remove it: faces met together at a vertex of DStretch may be dependent.
_REGULARISE = 1e-8
_REFINEMENTS = 3
#: Largest step problem (coordinates) whose Newton shift is the least eigenvalue of its
#: reduced Hessian; larger ones take a Gershgorin bound (O(d) memory).
DENSE_SHIFT = 400
#: Largest KKT system (rows) solved densely: below it sparse assembly costs more than it saves.
DENSE_KKT = 120


def least_squares(residual: Callable, x: np.ndarray, a, b: np.ndarray,
                  interior: Callable[[], Optional[np.ndarray]], patience: int = _ITERATIONS,
                  curvature: Optional[Callable] = None) -> Tuple[np.ndarray, np.ndarray]:
    """Minimise ``|residual(x)|^2`` over ``{x : a x <= b}`` from a point of it.

    Levenberg-Marquardt with Moré's scaling; steps are projected on the faces they would
    leave and cut where they meet another (:func:`_step`): a minimum on a face is met
    exactly.  Near a singular triangle fold angles go like the square root of the slack,
    Gauss-Newton steps are too short and vanish on the face (the Jacobian reports the
    one-sided infinite slope as 0), so a step that beats its model is repeated while the
    cost drops, and when no step helps on a face the point moves a fraction
    ``_ESCAPES`` of the way to an interior point.  Each iteration calls ``budget.check``.

    Parameters
    ----------
    residual : callable
        ``x -> (r, J)``, shapes (m,) and (m, d) (J dense or scipy.sparse).
    x : ndarray, shape (d,)
    a, b : scipy.sparse matrix or ndarray, shape (K, d), and ndarray, shape (K,)
    interior : callable
        ``() -> ndarray of shape (d,)`` with every slack positive, or None (then no
        escapes); called only when an escape is tried.
    patience : int
        Give up when ``patience`` iterations have not halved the cost.
    curvature : callable, optional
        ``(x, r) -> sum_k r[k] * Hessian of r[k]`` (sparse, (d, d)): Newton steps are tried
        first, for minima with large residuals (unreachable targets), where Gauss-Newton
        zig-zags along curved valleys.

    Returns
    -------
    x : ndarray, shape (d,)
    r : ndarray, shape (m,)
    """
    a, residual = scipy.sparse.csr_matrix(a), _sparse(residual)
    r, jac = residual(x)
    if not len(x):
        return x, r
    cost, damping, escape = float(r @ r), _DAMPING[0], True
    history, norms = [cost], np.zeros(len(x))
    for _ in range(_ITERATIONS):
        budget.check()
        if _done(cost, r, damping, history, patience):
            break
        norms = np.maximum(norms, np.sqrt(np.asarray(jac.multiply(jac).sum(axis=0)).ravel()))
        better, moved = _iterate(residual, (x, r, jac, cost), a, b, damping, norms,
                                 interior if escape else lambda: None, curvature)
        escape = better is not None             # escapes from one point are tried once
        if better is None:
            if not moved:
                break
            damping *= 10.0
        else:
            stalled = cost - better[3] <= 1e-14 * cost
            x, r, jac, cost = better
            damping = max(damping * 0.1, _DAMPING[1])
            if stalled:
                break
        history.append(cost)
    return x, r


def _done(cost: float, r: np.ndarray, damping: float, history: list, patience: int) -> bool:
    """Whether a solve stops: converged, no finite cost, damped out or out of patience."""
    return (not np.isfinite(cost) or np.max(np.abs(r), initial=0.0) <= _CONVERGED
            or damping > _DAMPING[2]
            or (len(history) > patience and cost > 0.5 * history[-patience - 1]))


def _sparse(residual: Callable) -> Callable:
    """``residual`` with its Jacobian as a scipy.sparse.csr_matrix."""
    def wrapped(x: np.ndarray):
        r, jac = residual(x)
        return np.asarray(r, dtype=float), scipy.sparse.csr_matrix(jac)
    return wrapped


def _iterate(residual: Callable, here: Tuple, a, b: np.ndarray, damping: float,
             norms: np.ndarray, interior: Callable, curvature: Optional[Callable]):
    """One iteration from ``here = (x, r, J, cost)``: ``(better point or None, moved)``.

    Tries the Newton step (when ``curvature`` is given), then the Gauss-Newton step, then
    escapes from a face; a Gauss-Newton step that beats its model is extrapolated.
    ``moved`` is False when no step could move at all.
    """
    x, r, jac, cost = here
    slack = b - a @ x
    step = _step(r, jac, a, slack, damping, norms)
    steps = [step]
    second = None if curvature is None else scipy.sparse.csr_matrix(curvature(x, r))
    if second is not None and np.all(np.isfinite(second.data)):    # else Gauss-Newton only
        steps.insert(0, _step(r, jac, a, slack, damping, norms, second))
    moved = any(np.any(s) for s in steps)
    better = _lower(residual, [x + s for s in steps if np.any(s)], cost)
    if better is None and np.min(slack) <= ON_FACE and interior() is not None:
        better = _lower(residual, [x + f * (interior() - x) for f in _ESCAPES], cost)
        return better, moved or better is not None
    model = r + jac @ step
    if better is not None and np.array_equal(better[0], x + step) \
            and cost - better[3] > 2.0 * (cost - float(model @ model)):
        better = _extrapolate(residual, better, step, a, b)
    return better, moved


def _lower(residual: Callable, points, cost: float):
    """The first of ``points`` whose cost is below ``cost``: ``(x, r, J, cost)``, or None."""
    for x in points:
        r, jac = residual(x)
        value = float(r @ r)
        if value < cost:
            return x, r, jac, value
    return None


def _extrapolate(residual: Callable, best, step: np.ndarray, a, b: np.ndarray):
    """Repeat ``step`` from ``best = (x, r, J, cost)``, doubling it, while the cost drops."""
    for _ in range(_EXTRAPOLATIONS):
        x = best[0]
        rate = a @ step
        ahead = rate > 0.0
        cut = min(1.0, np.min(np.maximum(b - a @ x, 0.0)[ahead] / rate[ahead], initial=1.0))
        better = _lower(residual, [x + cut * step], best[3]) if cut > 0.0 else None
        if better is None:
            break
        best, step = better, 2.0 * step
        if cut < 1.0:
            break
    return best


def _step(r: np.ndarray, jac, a, slack: np.ndarray, damping: float, norms: np.ndarray,
          second=None) -> np.ndarray:
    """One damped Gauss-Newton (or Newton) step inside ``{step : a step <= slack}``.

    Coordinate ``j`` is scaled by ``norms[j]``, the largest norm its Jacobian column has
    had (Moré).  Faces the point is on (slack <= ``ON_FACE``) that the step would leave
    join a working set and the step is recomputed on them (:func:`_on_faces`); it is then
    cut at the first other face it meets.  Shapes: ``r`` (m,), ``jac`` (m, d) and ``a``
    (K, d) scipy.sparse, ``slack`` (K,), ``norms`` (d,), ``second`` the sparse (d, d)
    second-order part of the Hessian of ``|r|^2 / 2`` (None: Gauss-Newton); returns (d,).
    """
    d = jac.shape[1]
    face = np.flatnonzero(slack <= ON_FACE)
    scale = 1.0 / np.maximum(norms, 1e-6 * max(float(norms.max()), 1e-150))
    to_scaled = scipy.sparse.diags(scale)
    jp = (jac @ to_scaled).tocsr()
    sp = None if second is None else (to_scaled @ second @ to_scaled).tocsr()
    on = a[face]
    rows = (on @ to_scaled).tocsr()
    active = np.zeros(len(face), dtype=bool)
    step = np.zeros(d)
    for _ in range(len(face) + 1):
        step = scale * _on_faces(r, jp, rows[np.flatnonzero(active)], damping, sp)
        leaving = (on @ step > _LEAVE * np.linalg.norm(step)) & ~active
        if not leaving.any():
            break
        active |= leaving
    rate = a @ step
    ahead = rate > _LEAVE * np.linalg.norm(step)
    ahead[face[active]] &= rate[face[active]] > _HELD * np.linalg.norm(step)
    cut = np.min(np.maximum(slack[ahead], 0.0) / rate[ahead], initial=1.0)
    return min(cut, 1.0) * step


def _on_faces(r: np.ndarray, jac, rows, damping: float, second=None) -> np.ndarray:
    """The scaled step ``u`` (d,): the minimiser of the model on ``rows @ u = 0``.

    The model is ``|r + J u|^2 / 2 + damping |u|^2 / 2`` (Gauss-Newton), or with
    ``second`` (the rest of the Hessian) ``g u + u (second + J^T J + shift) u / 2``, the
    shift making it convex (:func:`_shift`).  Only the coordinates the residuals use and
    those tied to them through ``rows`` move (the others' equations are homogeneous); the
    KKT system ``[[B, J^T, R^T], [J, -I, 0], [R, 0, -eps I]]`` is sparse, of the size of
    that component, and solved by sparse LU with refinement.  A failed factorisation
    (a singular system) gives no step.
    """
    d = jac.shape[1]
    rows = scipy.sparse.diags(1.0 / np.sqrt(np.asarray(rows.multiply(rows).sum(axis=1))
                                            .ravel())) @ rows
    cols, keep = _component(jac, rows, second)
    jc, rc = jac[:, cols], rows[keep][:, cols]
    m, k, c = jc.shape[0], rc.shape[0], len(cols)
    block = damping * scipy.sparse.identity(c) if second is None \
        else second[cols][:, cols] + _shift(second[cols][:, cols], jc, rc, damping) \
        * scipy.sparse.identity(c)
    rhs = np.r_[-(jc.T @ r), np.zeros(m + k)]
    step = np.zeros(d)
    z = _kkt_solve(block, jc, rc, rhs)
    if z is not None and np.all(np.isfinite(z)):
        step[cols] = z[:c]
    return step


def _kkt_solve(block, jc, rc, rhs: np.ndarray) -> Optional[np.ndarray]:
    """The solution of ``[[B, J^T, R^T], [J, -I, 0], [R, 0, 0]] z = rhs`` by LU of the
    system with ``-_REGULARISE`` on the R block, refined; dense up to ``DENSE_KKT`` rows.
    None when the factorisation fails (a singular system)."""
    c, m, k = block.shape[0], jc.shape[0], rc.shape[0]
    kkt = scipy.sparse.bmat([[block, jc.T, rc.T], [jc, -scipy.sparse.identity(m), None],
                             [rc, None, None]], format='csc') if c + m + k > DENSE_KKT \
        else np.block([[_dense(block), _dense(jc).T, _dense(rc).T],
                       [_dense(jc), -np.eye(m), np.zeros((m, k))],
                       [_dense(rc), np.zeros((k, m)), np.zeros((k, k))]])
    shift = np.r_[np.zeros(c + m), np.full(k, _REGULARISE)]
    try:
        if isinstance(kkt, np.ndarray):
            with warnings.catch_warnings():            # a zero pivot: checked below
                warnings.simplefilter('ignore', scipy.linalg.LinAlgWarning)
                factors = scipy.linalg.lu_factor(kkt - np.diag(shift), check_finite=False)
            if not np.all(np.abs(np.diag(factors[0])) > 0):
                return None
            solve = partial(scipy.linalg.lu_solve, factors, check_finite=False)
        else:
            solve = scipy.sparse.linalg.splu((kkt - scipy.sparse.diags(shift)).tocsc()).solve
    except RuntimeError:
        return None
    z = solve(rhs)
    for _ in range(_REFINEMENTS):
        z = z + solve(rhs - kkt @ z)
    return z


def _dense(matrix) -> np.ndarray:
    return matrix.toarray() if scipy.sparse.issparse(matrix) else np.asarray(matrix)


def _component(jac, rows, second) -> Tuple[np.ndarray, np.ndarray]:
    """Coordinates (c,) joined to those the residuals (and ``second``) use by ``rows``
    sharing a coordinate, and which rows (k,) bool; O(nnz)."""
    used = np.zeros(jac.shape[1], dtype=bool)
    used[jac.indices] = True
    if second is not None:
        used[second.indices] = True
    if not rows.shape[0]:
        return np.flatnonzero(used), np.zeros(0, dtype=bool)
    d, k = jac.shape[1], rows.shape[0]
    link = scipy.sparse.bmat([[None, rows.T], [rows, None]], format='csr')
    _, label = connected_components(abs(link).sign(), directed=False)
    wanted = np.isin(label, np.unique(label[:d][used]))
    return np.flatnonzero(wanted[:d]), wanted[d:d + k]


def _shift(second, jac, rows, damping: float) -> float:
    """Shift making ``second + J^T J + shift I`` positive definite on ``rows @ u = 0``.

    Up to ``DENSE_SHIFT`` coordinates: the least eigenvalue of the reduced Hessian; above,
    Gershgorin's bound on ``second`` (``J^T J`` is positive semidefinite).  Plus
    ``damping`` and 1e-12 of the Hessian's size.
    """
    c = second.shape[0]
    if c <= DENSE_SHIFT:
        hess = second.toarray() + (jac.T @ jac).toarray()
        basis = _null_space(rows.toarray()) if rows.shape[0] else np.eye(c)
        reduced = basis.T @ hess @ basis
        try:
            lowest = float(np.linalg.eigvalsh(reduced)[0]) if len(reduced) else 0.0
        except np.linalg.LinAlgError:              # no convergence: Gershgorin's bound below
            lowest = -float(np.abs(reduced).sum(axis=1).max())
        size = float(np.abs(hess).max(initial=0.0))
    else:
        magnitude = abs(second)
        diagonal = second.diagonal()
        lowest = float(np.min(2 * diagonal - np.asarray(magnitude.sum(axis=1)).ravel()))
        size = float(magnitude.max())
    return damping + max(0.0, -lowest) + 1e-12 * max(1.0, size)


def _null_space(rows: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of ``rows`` (k, d), shape (d, d - rank)."""
    _, singular, vt = scipy.linalg.svd(rows, lapack_driver='gesvd')
    rank = int(np.sum(singular > 1e-10 * singular[0]))
    return vt[rank:].T


def chebyshev_centre(a: np.ndarray, b: np.ndarray) -> Optional[np.ndarray]:
    """Centre of the largest ball in ``{y : a y <= b}`` (HiGHS LP), or None if it is flat."""
    centre, radius = largest_ball(a, b, max_radius=1.0)
    return centre if radius > 1e-9 else None
