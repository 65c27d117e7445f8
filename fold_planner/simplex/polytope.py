"""Polytopes ``{x : a @ x <= b}``: the largest inscribed ball, the L1-nearest point with some
coordinates fixed (HiGHS LPs), where a segment leaves, and uniform draws in intervals."""

from typing import Optional, Tuple

import numpy as np
import scipy.optimize
import scipy.sparse


def largest_ball(a, b: np.ndarray, max_radius: Optional[float] = None
                 ) -> Tuple[Optional[np.ndarray], float]:
    """Centre and radius of the largest ball in ``{x : a @ x <= b}`` (HiGHS LP).

    ``a`` is dense or scipy.sparse, shape (m, d); the radius is capped at ``max_radius``
    when given.  The centre is None when the LP has no solution.
    """
    norms = np.sqrt(np.asarray(scipy.sparse.csr_matrix(a).multiply(a).sum(axis=1))).ravel()
    a_ub = scipy.sparse.hstack([scipy.sparse.csr_matrix(a),
                                scipy.sparse.csr_matrix(norms[:, None])], format='csr')
    cost = np.zeros(a.shape[1] + 1)
    cost[-1] = -1.0
    bounds = [(None, None)] * a.shape[1] + [(None, max_radius)]
    res = scipy.optimize.linprog(cost, A_ub=a_ub, b_ub=b, bounds=bounds, method='highs')
    if res.status != 0:
        return None, 0.0
    return res.x[:-1], float(res.x[-1])


def nearest_l1(a, b: np.ndarray, point: np.ndarray, cols: np.ndarray,
               values: np.ndarray) -> Optional[np.ndarray]:
    """The point of ``{x : a @ x <= b, x[cols] = values}`` nearest ``point`` in the L1 norm
    (fewest, smallest changes; HiGHS LP), or None when the LP has no solution.

    ``a`` sparse, shape (K, d); ``point`` shape (d,).  Variables ``x`` and ``t >= |x - point|``.
    """
    d = len(point)
    eye = scipy.sparse.identity(d, format='csr')
    a_ub = scipy.sparse.bmat([[a, None], [eye, -eye], [-eye, -eye]], format='csr')
    bounds = np.column_stack([np.full(2 * d, -np.inf), np.full(2 * d, np.inf)])
    bounds[cols] = np.asarray(values, dtype=float)[:, None]
    res = scipy.optimize.linprog(np.r_[np.zeros(d), np.ones(d)], A_ub=a_ub,
                                 b_ub=np.r_[b, point, -point], bounds=bounds, method='highs')
    if res.status != 0 or not np.all(np.isfinite(res.x)):
        return None
    x = res.x[:d]
    x[cols] = values
    return x


def uniform_in(u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Map uniforms ``u`` in ``[0, 1)`` into ``[lo, hi]`` (``lo`` where empty by rounding)."""
    return lo + u * np.maximum(hi - lo, 0.0)


def toward(a, b: np.ndarray, centre: np.ndarray, point: np.ndarray,
           inside: float = 0.0) -> np.ndarray:
    """The point of the segment from ``centre`` to ``point`` where it leaves
    ``{x : a @ x <= b}`` (``point`` itself when inside), ``inside`` of that way back.

    ``a`` dense or sparse, shape (K, d); ``centre`` inside, ``point`` any, shape (d,).
    """
    step = a @ (point - centre)
    room = b - a @ centre
    ahead = step > 0
    lam = float(np.min(room[ahead] / step[ahead], initial=np.inf))
    return centre + (1.0 if lam >= 1.0 else (1.0 - inside) * lam) * (point - centre)
