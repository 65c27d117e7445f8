"""Collisions of one vertex: proper crossings of the arcs of its spherical polygon.

Panel ``i`` is the wedge between creases ``i`` and ``i + 1``; seen from the
apex it is the minor arc ``P[i] P[i+1]`` of the unit sphere.  Two
non-adjacent panels intersect beyond the apex exactly when their arcs cross
(DESIGN.md section 3, "Collisions of one vertex").  Arcs that overlap along
one great circle (stacked layers of a fully folded state) and arcs that
touch at an endpoint are contact, not crossing.

Sign convention: the *side* of a point ``X`` with respect to arc ``k`` is
the sign of ``u_k . X`` with ``u_k = unit(P[k] x P[k+1])``, i.e. of the
determinant ``det[P[k], P[k+1], X]`` scaled to the sine of the angular
distance of ``X`` from the arc's great circle; it is 0 within ``tol``.
"""

from typing import Optional, Tuple

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.spherical import cross

#: Entries of the (configs, n, n) side matrices computed at once; bounds the memory.
CHUNK_ENTRIES = 1 << 21


def _sides(values: np.ndarray, tol: float) -> np.ndarray:
    """Sign of scaled determinants as int8, 0 where ``|value| <= tol``."""
    return (np.asarray(values > tol, dtype=np.int8) - np.asarray(values < -tol, dtype=np.int8))


def _proper(s_c, s_d, s_a, s_b) -> np.ndarray:
    """Whether minor arcs AB and CD cross properly, from the sides of their endpoints.

    ``s_c, s_d`` are the sides of C and D with respect to arc AB, ``s_a, s_b``
    those of A and B with respect to arc CD (int8 arrays, any matching shape).
    Both pairs must straddle strictly.  The great circles then meet in ``+-X``
    with ``X = (A x B) x (C x D) = det[A, B, D] C - det[A, B, C] D``: one of
    them lies on AB (the one with ``X . (A + B) > 0``), one on CD, and the
    arcs meet iff it is the same one.  Expanding the dot products,
    ``sign(X . (C + D)) = sign(det[A, B, D])`` and
    ``sign(X . (A + B)) = sign(det[C, D, A])``, so the antipodal case is
    excluded by ``s_a == s_d``.
    """
    return (s_c * s_d == -1) & (s_a * s_b == -1) & (s_a == s_d)


def _arc_normals(a: np.ndarray, b: np.ndarray, what: str) -> np.ndarray:
    """Unit normals ``unit(a x b)`` of minor arcs, shape (..., 3); degenerate arcs raise.

    ``what`` names the input and the meaning of the index in the message.
    """
    normal = cross(a, b)
    norm = np.linalg.norm(normal, axis=-1, keepdims=True)
    if np.any(norm <= 1e-12):
        index = tuple(np.argwhere(norm[..., 0] <= 1e-12)[0].tolist())
        raise FoldInputError(f'{what} {index}: the arc has coincident or antipodal ends, so it '
                             'has no great circle (sector angles must lie in (0, pi))')
    return normal / norm


def _as_unit(values, name: str, min_points: Optional[int]) -> np.ndarray:
    """Unit vectors from user input, or a FoldInputError naming ``name``.

    Shape (..., 3) when ``min_points`` is None, else (..., n, 3) with
    ``n >= min_points``.
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'{name}: not an array of 3-vectors') from None
    if min_points is None:
        if arr.ndim < 1 or arr.shape[-1] != 3:
            raise FoldInputError(f'{name}: expected shape (..., 3), got {arr.shape}')
    elif arr.ndim < 2 or arr.shape[-1] != 3 or arr.shape[-2] < min_points:
        raise FoldInputError(f'{name}: expected shape (..., n, 3) with n >= {min_points}, got '
                             f'{arr.shape}')
    norm = np.linalg.norm(arr, axis=-1, keepdims=True)
    if not np.all(np.isfinite(arr)) or np.any(norm < 1e-12):
        raise FoldInputError(f'{name}: vectors must be finite and non-zero')
    return arr / norm


def _check_tol(tol: float) -> float:
    if not (isinstance(tol, (int, float, np.number)) and np.isfinite(tol) and tol >= 0):
        raise FoldInputError(f'tol: {tol!r} must be a finite number >= 0 (sine of an angle)')
    return float(tol)


def arcs_cross(a, b, c, d, tol: float = 1e-9) -> np.ndarray:
    """Whether minor arcs ``AB`` and ``CD`` of the unit sphere cross properly.

    Parameters
    ----------
    a, b, c, d : array_like, shape (..., 3)
        Arc endpoints (normalised here); each arc shorter than pi.  Shapes
        broadcast.
    tol : float
        A point counts as off a great circle only beyond this sine of its
        angular distance, so collinear (stacked) arcs and endpoint contacts
        are not crossings.

    Returns
    -------
    ndarray of bool, shape (...)
    """
    tol = _check_tol(tol)
    a, b, c, d = (_as_unit(v, name, None) for v, name in zip((a, b, c, d), 'abcd'))
    u_ab, u_cd = _arc_normals(a, b, 'a, b at'), _arc_normals(c, d, 'c, d at')
    side = (lambda u, x: _sides(np.sum(u * x, axis=-1), tol))
    return _proper(side(u_ab, c), side(u_ab, d), side(u_cd, a), side(u_cd, b))


def _pair_mask(n: int) -> np.ndarray:
    """Non-adjacent arc pairs ``i < j`` of a closed n-gon, shape (n, n) bool."""
    mask = np.triu(np.ones((n, n), dtype=bool), 2)
    mask[0, n - 1] = False
    return mask


def _chunk_crossings(points: np.ndarray, normals: np.ndarray, tol: float) -> np.ndarray:
    """Crossing matrix of a chunk of polygons, shape (c, n, n) bool, upper triangle only.

    ``points`` and the arc normals ``normals`` have shape (c, n, 3).
    ``side[k, m]`` is the side of ``P[m]`` w.r.t. arc ``k``; arcs ``i`` and
    ``j`` have ends ``(P[i], P[i+1])`` and ``(P[j], P[j+1])``.
    """
    side = _sides(normals @ np.swapaxes(points, -1, -2), tol)         # (c, n, n)
    side_next = np.roll(side, -1, axis=-1)                              # side[k, m + 1]
    hit = _proper(side, side_next, np.swapaxes(side, -1, -2), np.swapaxes(side_next, -1, -2))
    return hit & _pair_mask(points.shape[-2])


def _first_pairs(points: np.ndarray, tol: float, stop_early: bool) -> np.ndarray:
    """First crossing pair ``(i, j)`` of every polygon of a flat batch, -1 where none.

    Parameters
    ----------
    points : ndarray, shape (N, n, 3)
        Unit crease directions.
    stop_early : bool
        Skip the chunks after the first one that has a crossing (their rows
        stay -1): enough to find the first crossing of a path.

    Returns
    -------
    ndarray of int, shape (N, 2)
    """
    count, n = points.shape[0], points.shape[1]
    pairs = np.full((count, 2), -1, dtype=np.intp)
    if n < 4:
        return pairs                  # every pair of arcs of a triangle is adjacent
    normals = _arc_normals(points, np.roll(points, -1, axis=-2),
                           'points at (configuration, arc)')
    step = max(1, CHUNK_ENTRIES // (n * n))
    for start in range(0, count, step):
        part = slice(start, start + step)
        flat = _chunk_crossings(points[part], normals[part], tol).reshape(-1, n * n)
        found = flat.any(axis=1)
        first = np.argmax(flat, axis=1)                   # row-major: least i, then least j
        pairs[part][found] = np.stack(np.divmod(first[found], n), axis=-1)
        if stop_early and found.any():
            break
    return pairs


def first_crossings(points, tol: float = 1e-9) -> np.ndarray:
    """First crossing pair of arcs (panels) of every configuration.

    Parameters
    ----------
    points : array_like, shape (..., n, 3)
        Crease directions (normalised here); consecutive ones span sector
        angles in ``(0, pi)``.
    tol : float
        See :func:`arcs_cross`.

    Returns
    -------
    ndarray of int, shape (..., 2)
        ``(i, j)`` with ``i < j``, the lexicographically first pair of
        non-adjacent arcs ``P[i] P[i+1]`` and ``P[j] P[j+1]`` that cross;
        ``(-1, -1)`` for a collision-free configuration.
    """
    tol = _check_tol(tol)
    pts = _as_unit(points, 'points', 3)
    flat = pts.reshape((-1,) + pts.shape[-2:])
    return _first_pairs(flat, tol, False).reshape(pts.shape[:-2] + (2,))


def arc_crossings(points, tol: float = 1e-9) -> np.ndarray:
    """Whether each configuration has a proper crossing of non-adjacent arcs.

    Parameters
    ----------
    points : array_like, shape (..., n, 3)
        Crease directions, e.g. ``Deformations.crease_directions``.
    tol : float
        See :func:`arcs_cross`.

    Returns
    -------
    ndarray of bool, shape (...)
        True where two panels intersect (e.g. shape (N,) for (N, n, 3)).
    """
    return first_crossings(points, tol)[..., 0] >= 0


def crossing_pairs(points, tol: float = 1e-9) -> np.ndarray:
    """All crossing pairs of one configuration.

    Parameters
    ----------
    points : array_like, shape (n, 3)
    tol : float
        See :func:`arcs_cross`.

    Returns
    -------
    ndarray of int, shape (K, 2)
        Pairs ``(i, j)``, ``i < j``, of panels that intersect, sorted.
    """
    tol = _check_tol(tol)
    pts = _as_unit(points, 'points', 3)
    if pts.ndim != 2:
        raise FoldInputError(f'points: expected one configuration of shape (n, 3), got '
                             f'{pts.shape}')
    if pts.shape[0] < 4:
        return np.zeros((0, 2), dtype=np.intp)
    normals = _arc_normals(pts, np.roll(pts, -1, axis=0), 'points at arc')
    return np.argwhere(_chunk_crossings(pts[None], normals[None], tol)[0])


def first_crossing(points, tol: float = 1e-9) -> Optional[Tuple[int, int, int]]:
    """First crossing along a path of configurations.

    Parameters
    ----------
    points : array_like, shape (N, n, 3) or (n, 3)
        Crease directions at the points of a path (one configuration is point 0).
    tol : float
        See :func:`arcs_cross`.

    Returns
    -------
    (point, i, j) or None
        The earliest point with a crossing and its first crossing pair of
        arcs (panels) ``i < j``; None when the path is collision-free at all
        its points.
    """
    tol = _check_tol(tol)
    pts = _as_unit(points, 'points', 3)
    if pts.ndim == 2:
        pts = pts[None]
    elif pts.ndim != 3:
        raise FoldInputError(f'points: expected shape (N, n, 3) or (n, 3), got {pts.shape}')
    pairs = _first_pairs(pts, tol, True)
    hits = np.flatnonzero(pairs[:, 0] >= 0)
    if hits.size == 0:
        return None
    point = int(hits[0])
    return point, int(pairs[point, 0]), int(pairs[point, 1])


def path_collision(points, tol: float = 1e-9) -> Optional[str]:
    """Check a whole path for panel collisions.

    Parameters
    ----------
    points : array_like, shape (N, n, 3) or (n, 3)
        Crease directions at the points of the path.
    tol : float
        See :func:`arcs_cross`.

    Returns
    -------
    str or None
        ``'panels i and j intersect at point k'`` for the first crossing, or
        None.  Only the given points are tested: sample the path finely
        enough that a collision cannot start and end between two of them.
    """
    hit = first_crossing(points, tol)
    if hit is None:
        return None
    point, i, j = hit
    return f'panels {i} and {j} intersect at point {point}'
