"""Compiled (numba) face-face penetration of many states of a large pattern: the test of
:mod:`fold_planner.patterns.face_collision` (Moeller's interval test on triangle pairs of
faces that share no edge), with a sweep along x over the triangles' bounding boxes as the
broad phase instead of a k-d tree and numpy's gathered arrays.

:func:`first_hit` tests the states in order and stops at the first with a penetrating pair;
of that state's pairs it returns the least ``(i, j)``.  It finds the same first state as the
numpy code to rounding; the pair of faces it names there may be another (numpy's is the
first of the k-d tree's order).
"""

import numpy as np
from numba import njit

_jit = njit(cache=True, error_model='numpy')


@_jit
def _sub(p: np.ndarray, q: np.ndarray):
    """``p - q`` for points (3,), as a tuple."""
    return p[0] - q[0], p[1] - q[1], p[2] - q[2]


@_jit
def _cross(u, v):
    """``u x v`` of 3-tuples."""
    return u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]


@_jit
def _dot(u, v) -> float:
    """``u . v`` of 3-tuples (or points (3,))."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@_jit
def _unit(u):
    """``u`` over its norm (a zero vector stays zero)."""
    size = max(np.sqrt(_dot(u, u)), 1e-300)
    return u[0] / size, u[1] / size, u[2] / size


@_jit
def _normal(t: np.ndarray):
    """The (unnormalised) normal of triangle ``t`` (3, 3), a tuple."""
    return _cross(_sub(t[1], t[0]), _sub(t[2], t[0]))


@_jit
def _distances(a: np.ndarray, b: np.ndarray, tol: float):
    """Signed distances of ``a``'s three corners from ``b``'s plane (those within ``tol``
    set to 0), and whether ``a`` crosses the plane (not all beyond ``tol`` on one side, not
    all in it)."""
    n = _unit(_normal(b))
    d0, d1, d2 = _dot(_sub(a[0], b[0]), n), _dot(_sub(a[1], b[0]), n), \
        _dot(_sub(a[2], b[0]), n)
    d = (0.0 if abs(d0) <= tol else d0, 0.0 if abs(d1) <= tol else d1,
         0.0 if abs(d2) <= tol else d2)
    apart = min(d0, d1, d2) > tol or max(d0, d1, d2) < -tol
    return d, not apart and not (d[0] == 0.0 and d[1] == 0.0 and d[2] == 0.0)


@_jit
def _interval(p: np.ndarray, d, line):
    """Where the plane with corner distances ``d`` cuts triangle ``p`` (3, 3): an interval
    of positions along ``line``."""
    lo, hi = np.inf, -np.inf
    for i in range(3):
        j = (i + 1) % 3
        if d[i] * d[j] < 0:
            w = d[i] / (d[i] - d[j])
            t = _dot(p[i], line) + w * _dot(_sub(p[j], p[i]), line)
            lo, hi = min(lo, t), max(hi, t)
        if d[i] == 0.0:
            t = _dot(p[i], line)
            lo, hi = min(lo, t), max(hi, t)
    return lo, hi


@_jit
def _penetrate(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
    """Whether triangles ``a`` and ``b`` (3, 3) penetrate by more than ``tol``."""
    da, cross_a = _distances(a, b, tol)
    if not cross_a:
        return False
    db, cross_b = _distances(b, a, tol)
    if not cross_b:
        return False
    line = _unit(_cross(_normal(a), _normal(b)))
    lo_a, hi_a = _interval(a, da, line)
    lo_b, hi_b = _interval(b, db, line)
    return min(hi_a, hi_b) - max(lo_a, lo_b) > tol


@_jit
def _hinged(f: int, g: int, ptr: np.ndarray, hinged: np.ndarray) -> bool:
    """Whether faces ``f`` and ``g`` are one face or share an edge (``hinged[ptr[f]:
    ptr[f + 1]]`` lists ``f``'s neighbours)."""
    if f == g:
        return True
    for k in range(ptr[f], ptr[f + 1]):
        if hinged[k] == g:
            return True
    return False


@_jit
def _state_hit(p: np.ndarray, owner: np.ndarray, ptr: np.ndarray, hinged: np.ndarray,
               tol: float):
    """The least pair ``(i, j)``, ``i < j``, of triangles ``p`` (T, 3, 3) of faces that
    share no edge that penetrate, or ``(-1, -1)``: boxes swept along x."""
    count = p.shape[0]
    low, high = np.empty((count, 3)), np.empty((count, 3))
    for t in range(count):
        for c in range(3):
            low[t, c] = min(p[t, 0, c], p[t, 1, c], p[t, 2, c]) - tol
            high[t, c] = max(p[t, 0, c], p[t, 1, c], p[t, 2, c])
    order = np.argsort(low[:, 0])
    best_i, best_j = -1, -1
    for s in range(count):
        t = order[s]
        for r in range(s + 1, count):
            u = order[r]
            if low[u, 0] > high[t, 0]:
                break
            if low[t, 1] > high[u, 1] or low[u, 1] > high[t, 1] or \
                    low[t, 2] > high[u, 2] or low[u, 2] > high[t, 2]:
                continue
            i, j = min(t, u), max(t, u)
            if best_i >= 0 and (i > best_i or (i == best_i and j > best_j)):
                continue
            if not _hinged(owner[i], owner[j], ptr, hinged) and _penetrate(p[i], p[j], tol):
                best_i, best_j = i, j
    return best_i, best_j


@_jit
def first_hit(p: np.ndarray, owner: np.ndarray, ptr: np.ndarray, hinged: np.ndarray,
              tol: float):
    """The first state of triangles ``p`` (N, T, 3, 3), m, where two triangles of faces
    that share no edge (``owner`` (T,) their faces; ``hinged[ptr[f]:ptr[f + 1]]`` the faces
    sharing an edge with face ``f``) penetrate by more than ``tol`` m, and that state's
    least such pair: ``(n, i, j)``, or ``(-1, -1, -1)`` when none does."""
    for n in range(p.shape[0]):
        i, j = _state_hit(p[n], owner, ptr, hinged, tol)
        if i >= 0:
            return n, i, j
    return -1, -1, -1


def warm() -> None:
    """Compile :func:`first_hit` (or load it from the cache) on two triangles."""
    first_hit(np.zeros((1, 2, 3, 3)), np.arange(2, dtype=np.int64), np.zeros(3, dtype=np.int64),
              np.zeros(0, dtype=np.int64), 1e-9)
