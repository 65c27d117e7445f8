"""Bounded least squares of the fold-angle solves: scipy's exact trust-region steps for
small problems, Levenberg-Marquardt projected on the box, each step one sparse direct solve,
for large ones (:func:`bounded_least_squares`).

scipy's ``trf`` with LSMR, which the fold-angle solves of large patterns used, spends
hundreds of LSMR iterations on every step of these ill-conditioned closure equations (a
6x6 waterbomb tessellation's plan made 7000 of them, 39 ms each).  Here every step solves
the damped normal equations of the creases that are not held at a bound

    (J_F^T J_F + lambda D_F) s_F = -g_F,     D = diag(J^T J)

by sparse LU, and the step is projected on the box; a crease at a bound stays there while
the gradient, or the step solved with it free, pushes it out (an active set).  The damping
follows Nielsen's rule from the ratio of the actual to the predicted decrease.
"""

from typing import Callable, Optional, Tuple

import numpy as np
import scipy.optimize
import scipy.sparse
import scipy.sparse.linalg

#: Unknowns up to which :func:`bounded_least_squares` takes scipy's exact trust-region
#: steps (a dense SVD each).
DENSE = 300
#: Initial damping ``lambda`` (of ``D = diag(J^T J)``).
DAMPING = 1e-3
#: Most solves of one step as columns are held at their bounds.
HOLDS = 10
#: Smallest diagonal scale (relative to the largest) of a column the equations hardly see.
FLOOR = 1e-12
#: A step whose predicted decrease is below this share of the cost ends the solve: the
#: least squares have stalled (a pull towards the start leaves a cost that is not 0, and
#: the damping then grew step after step with nothing to gain).
STALLED = 1e-12


#: ``x -> (r (m,), J (m, d) scipy.sparse)``.
Residuals = Callable[[np.ndarray], Tuple[np.ndarray, scipy.sparse.spmatrix]]


def bounded_least_squares(fun: Residuals, x0: np.ndarray, low: np.ndarray, high: np.ndarray,
                          evaluations: int, tolerance: float = 1e-15) -> np.ndarray:
    """``argmin |r(x)|^2`` over ``low <= x <= high`` (``fun`` as :func:`bounded_lm`'s): by
    scipy's ``trf`` with exact steps (:func:`trf`) up to ``DENSE`` unknowns, else by
    :func:`bounded_lm` (to ``tolerance``)."""
    if len(x0) > DENSE:
        return bounded_lm(fun, x0, low, high, evaluations, tolerance)
    return trf(fun, x0, low, high, evaluations, exact=True)


def trf(fun: Residuals, x0: np.ndarray, low: np.ndarray, high: np.ndarray, evaluations: int,
        exact: bool) -> np.ndarray:
    """scipy's ``trf`` on ``fun`` (as :func:`bounded_lm`'s) from ``x0`` clipped into the
    box, to its tolerances of 1e-15 but a cost that decreases by less than ``STALLED`` of
    itself, with exact steps (a dense SVD) or LSMR; the residuals and the Jacobian at each
    point come from one evaluation of ``fun``."""
    last: dict = {}

    def at(x: np.ndarray):
        key = x.tobytes()
        if last.get('key') != key:
            last.update(key=key, value=fun(x))
        return last['value']
    return scipy.optimize.least_squares(
        lambda x: at(x)[0], np.clip(x0, low, high),
        jac=(lambda x: at(x)[1].toarray()) if exact else (lambda x: at(x)[1]),
        bounds=(low, high), method='trf', tr_solver='exact' if exact else 'lsmr',
        xtol=1e-15, ftol=STALLED, gtol=1e-15, max_nfev=evaluations).x


def bounded_lm(fun: Residuals, x0: np.ndarray, low: np.ndarray, high: np.ndarray, evaluations: int,
               tolerance: float = 1e-15) -> np.ndarray:
    """``argmin |r(x)|^2`` over ``low <= x <= high`` from ``x0`` (clipped into the box):
    ``fun(x) -> (r (m,), J (m, d) scipy.sparse)``; at most ``evaluations`` of ``fun``, and
    done when the largest residual is below ``tolerance``, a step no longer moves, or its
    predicted decrease is below ``STALLED`` of the cost."""
    x = np.clip(np.asarray(x0, dtype=float), low, high)
    r, jac = fun(x)
    cost, damping, grow = float(r @ r), DAMPING, 2.0
    for _ in range(max(evaluations - 1, 0)):
        if np.max(np.abs(r), initial=0.0) <= tolerance:
            break
        jac = scipy.sparse.csc_matrix(jac)
        move = _step(jac, r, x, low, high, damping)
        if move is None:
            break
        trial = np.clip(x + move, low, high)
        if not np.any(trial != x):
            break
        linear = r + jac @ (trial - x)
        predicted = cost - float(linear @ linear)
        if 0.0 <= predicted <= STALLED * cost:
            break
        r_new, jac_new = fun(trial)
        new = float(r_new @ r_new)
        if new < cost:
            ratio = (cost - new) / predicted if predicted > 0 else 0.0
            x, r, jac, cost = trial, r_new, jac_new, new
            damping *= max(1.0 / 3.0, 1.0 - (2.0 * ratio - 1.0) ** 3)
            grow = 2.0
        else:
            damping *= grow
            grow *= 2.0
    return x


def _step(jac: scipy.sparse.csc_matrix, r: np.ndarray, x: np.ndarray, low: np.ndarray,
          high: np.ndarray, damping: float) -> Optional[np.ndarray]:
    """The damped move (d,) of the columns not held at a bound, or None when none is free
    or the system is singular.  A column at a bound is held when the gradient pushes it
    out, and then also when the step solved without it held would (clipping that part
    afterwards would spoil the rest of the step): solved again until none does."""
    gradient = jac.T @ r
    held = ((x <= low) & (gradient > 0)) | ((x >= high) & (gradient < 0))
    for _ in range(HOLDS):
        free = np.flatnonzero(~held)
        if not free.size:
            return None
        move = _solved(jac, gradient, free, damping, len(x))
        if move is None:
            return None
        out = ~held & (((x <= low) & (move < 0)) | ((x >= high) & (move > 0)))
        if not np.any(out):
            break
        held |= out
    return move


def _solved(jac: scipy.sparse.csc_matrix, gradient: np.ndarray, free: np.ndarray,
            damping: float, size: int) -> Optional[np.ndarray]:
    """The damped Gauss-Newton move (``size``,) of the columns ``free``, the rest 0, or
    None when the system is singular."""
    part = jac[:, free]
    normal = (part.T @ part).tocsc()
    diagonal = normal.diagonal()
    scale = np.maximum(diagonal, FLOOR * max(float(diagonal.max(initial=0.0)), 1e-300))
    system = normal + scipy.sparse.diags(damping * scale, format='csc')
    try:
        solved = scipy.sparse.linalg.splu(system).solve(-gradient[free])
    except RuntimeError:
        return None
    move = np.zeros(size)
    move[free] = solved
    return move
