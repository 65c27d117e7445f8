"""Joint-angle baselines: what a hand-written loop-closure solver does.

The loop of a developable vertex closes when ``prod_i R(u_i, rho_i) = I`` (equation (1)
of the paper), ``u_i`` the crease axes in the flat state.  The baselines solve that
equation in the crease angles with ``scipy.optimize.least_squares`` and an analytic
Jacobian (prefix and suffix products), the strongest form of that approach.
"""

import time
from typing import Dict

import numpy as np
import scipy.optimize

from fold_planner import SingleVertexFold

#: Closure residual below which a point counts as closed.
CLOSED = 1e-9
#: A step between consecutive re-closed points longer than this many interpolation steps
#: is a jump (the solver fell onto another branch).
JUMP_FACTOR = 10.0


def flat_axes(fold: SingleVertexFold) -> np.ndarray:
    """Crease axes of the flat state, shape (n, 3)."""
    c = np.concatenate([[0.0], np.cumsum(fold.sector_angles)[:-1]])
    return np.stack([np.cos(c), np.sin(c), np.zeros_like(c)], axis=-1)


def _rotations(angles: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Rotations about ``axes`` (n, 3) by ``angles`` (n,), and the axes' cross-product
    matrices; both shape (n, 3, 3)."""
    k = np.zeros((len(axes), 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    k -= k.transpose(0, 2, 1)
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1 - c) * (k @ k), k


def closure_residual(angles: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Equation (1): ``prod_i R(u_i, rho_i) - I`` flattened, shape (9,)."""
    product = np.eye(3)
    for r in _rotations(angles, axes)[0]:
        product = product @ r
    return (product - np.eye(3)).ravel()


def closure_jacobian(angles: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Derivative of ``closure_residual`` in the angles, shape (9, n)."""
    rot, k = _rotations(angles, axes)
    n = len(angles)
    prefix, suffix = np.empty((n + 1, 3, 3)), np.empty((n + 1, 3, 3))
    prefix[0] = suffix[n] = np.eye(3)
    for i in range(n):
        prefix[i + 1] = prefix[i] @ rot[i]
        suffix[n - 1 - i] = rot[n - 1 - i] @ suffix[n - i]
    return (prefix[:-1] @ k @ rot @ suffix[1:]).reshape(n, 9).T


def close(guess: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Crease angles (n,) that close the loop, by least squares from ``guess``."""
    return scipy.optimize.least_squares(closure_residual, guess, jac=closure_jacobian,
                                        args=(axes,), xtol=1e-15, ftol=1e-15, gtol=1e-15).x


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * angle))


def interpolate_and_close(fold: SingleVertexFold, start: np.ndarray, goal: np.ndarray,
                          resolution: float, warm: bool) -> Dict[str, object]:
    """Straight crease-angle interpolation, re-closed at every point.

    Parameters
    ----------
    start, goal : ndarray, shape (n,)
        Fold angles of the two ends, rad.
    resolution : float
        Largest interpolation step of one crease, rad.
    warm : bool
        Start each solve from the previous closed point plus one interpolation step
        (continuation) instead of from the interpolated point itself (projection).

    Returns
    -------
    dict
        ``seconds``, ``points``, ``failed`` (points left open), ``jumps`` and
        ``reached`` (the last point is the goal).
    """
    axes = flat_axes(fold)
    delta = _wrap(goal - start)
    count = max(2, int(np.ceil(np.abs(delta).max() / resolution)) + 1)
    began = time.perf_counter()
    previous, failed, jumps = start, 0, 0
    step = delta / (count - 1)
    for s in np.linspace(0.0, 1.0, count)[1:]:
        closed = close(previous + step if warm else start + s * delta, axes)
        failed += bool(np.abs(closure_residual(closed, axes)).max() > CLOSED)
        jumps += bool(np.abs(_wrap(closed - previous)).max() > JUMP_FACTOR * resolution)
        previous = closed
    seconds = time.perf_counter() - began
    return {'seconds': seconds, 'points': count, 'failed': failed, 'jumps': jumps,
            'reached': bool(np.abs(_wrap(previous - goal)).max() < 1e-6)}
