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

from fold_planner import budget
from fold_planner.errors import FoldInputError
from fold_planner.geometry.spherical import cross

#: Entries of the (configs, arcs, n) side blocks computed at once; bounds the memory.
CHUNK_ENTRIES = 1 << 21
#: Arcs ``i`` whose crossings with all others are computed in one block.
BLOCK_ARCS = 128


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


def _block_crossings(points: np.ndarray, normals: np.ndarray, first: int, stop: int,
                     tol: float) -> np.ndarray:
    """Which arcs ``i`` in ``[first, stop)`` cross which arcs ``j > i + 1`` (non-adjacent)
    in a chunk of polygons: shape (c, stop - first, n) bool.

    ``points`` and the arc normals ``normals`` have shape (c, n, 3); arcs ``i`` and ``j``
    have ends ``(P[i], P[i+1])`` and ``(P[j], P[j+1])``.  Memory O(c (stop - first) n).
    """
    n = points.shape[-2]
    rows = np.arange(first, stop)
    ahead = _sides(normals[:, rows] @ np.swapaxes(points, -1, -2), tol)   # P[j] w.r.t. arc i
    back = _sides(points[:, rows] @ np.swapaxes(normals, -1, -2), tol)    # P[i] w.r.t. arc j
    back_next = _sides(points[:, (rows + 1) % n] @ np.swapaxes(normals, -1, -2), tol)
    hit = _proper(ahead, np.roll(ahead, -1, axis=-1), back, back_next)
    j = np.arange(n)[None, :]
    apart = (j > rows[:, None] + 1) & ~((rows[:, None] == 0) & (j == n - 1))
    return hit & apart


def _blocks(n: int) -> Tuple[int, int]:
    """Polygons per chunk and arcs per block: at most ``BLOCK_ARCS`` arcs (a tangled polygon
    leaves at its first block with a crossing) and ``CHUNK_ENTRIES`` entries a block."""
    rows = min(n, BLOCK_ARCS)
    return max(1, CHUNK_ENTRIES // (rows * n)), rows


def _first_pairs(points: np.ndarray, tol: float, stop_early: bool) -> np.ndarray:
    """First crossing pair ``(i, j)`` of every polygon of a flat batch, -1 where none.

    Arcs are tried in blocks of rows ``i`` (O(CHUNK_ENTRIES) memory, O(n^2) time per
    polygon); a polygon leaves the search at its first block with a crossing, which holds
    its lexicographically first pair.  :func:`fold_planner.budget.check` runs per block.

    Parameters
    ----------
    points : ndarray, shape (N, n, 3)
        Unit crease directions.
    stop_early : bool
        Only the first polygon with a crossing is wanted (the first crossing of a path):
        polygons after one with a crossing are not searched further (their rows may stay
        -1).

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
    configs, rows = _blocks(n)
    for start in range(0, count, configs):
        open_ = np.arange(start, min(count, start + configs))
        for first in range(0, n, rows):
            budget.check()
            hit = _block_crossings(points[open_], normals[open_], first,
                                   min(n, first + rows), tol).reshape(len(open_), -1)
            found = hit.any(axis=1)
            at = np.divmod(np.argmax(hit[found], axis=1), n)    # row-major: least i, then j
            pairs[open_[found]] = np.stack([at[0] + first, at[1]], axis=-1)
            open_ = open_[~found]
            if stop_early and found.any():
                open_ = open_[open_ < np.flatnonzero(pairs[:, 0] >= 0)[0]]
            if not open_.size:
                break
        if stop_early and np.any(pairs[:, 0] >= 0):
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
    normals = _arc_normals(pts, np.roll(pts, -1, axis=0), 'points at arc')[None]
    n, rows = len(pts), _blocks(len(pts))[1]
    found = []
    for first in range(0, n, rows):
        budget.check()
        block = _block_crossings(pts[None], normals, first, min(n, first + rows), tol)[0]
        found.append(np.argwhere(block) + [first, 0])
    return np.concatenate(found).astype(np.intp)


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
