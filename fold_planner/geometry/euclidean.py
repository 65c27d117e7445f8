"""Euclidean geometry of triangles and tetrahedra: the simplices of planar and spatial loops.

Lengths in m, squared lengths in m^2, angles in rad.  Functions broadcast over leading
dimensions; points and vectors live in the last axis (size 2 in the plane, 3 in space).
Where the data do not determine a point (coincident or collinear reference points: a
super-singular placement, DESIGN.md section 3) a function returns a finite point by a fixed
choice, documented with it; a caller must not take that point as determined.
"""

import numpy as np

from numpy.typing import ArrayLike

from fold_planner.errors import FoldInputError
from fold_planner.geometry.spherical import cross
from fold_planner.tolerances import COLLINEAR


_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
_X2 = np.array([1.0, 0.0])
_X3 = np.array([1.0, 0.0, 0.0])
_Pair = tuple[np.ndarray, np.ndarray]


def triangle_slacks(l1: ArrayLike, l2: ArrayLike, l3: ArrayLike) -> np.ndarray:
    """Slacks of the three Euclidean triangle inequalities.

    Parameters
    ----------
    l1, l2, l3 : array_like, shape (...)
        Side lengths of a candidate triangle, m.

    Returns
    -------
    ndarray, shape (..., 3)
        ``[l2 + l3 - l1, l1 + l3 - l2, l1 + l2 - l3]``, m.  The sides form a Euclidean
        triangle iff all three are ``>= 0``; it is singular (its vertices collinear) iff
        the smallest is 0.
    """
    l1, l2, l3 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (l1, l2, l3)))
    return np.stack([l2 + l3 - l1, l1 + l3 - l2, l1 + l2 - l3], axis=-1)


def third_side_interval(lo1: ArrayLike, hi1: ArrayLike, lo2: ArrayLike, hi2: ArrayLike) -> _Pair:
    """Range of the third side of a Euclidean triangle whose other sides vary in intervals.

    Parameters
    ----------
    lo1, hi1, lo2, hi2 : array_like, shape (...)
        The two known sides lie in ``[lo1, hi1]`` and ``[lo2, hi2]``, nonnegative, m.

    Returns
    -------
    lo, hi : ndarray, shape (...)
        The third side takes exactly the values in ``[lo, hi]``, m: ``lo = max(0, lo1 -
        hi2, lo2 - hi1)`` (the gap between the intervals), ``hi = hi1 + hi2``.  That is the
        union over the box of ``[|y - z|, y + z]``, and it is connected: it is the image of
        the connected ``box x [0, 1]`` under ``(y, z, t) -> |y - z| + 2 t min(y, z)``.
    """
    lo = np.maximum(0.0, np.maximum(np.subtract(lo1, hi2), np.subtract(lo2, hi1)))
    return lo, np.add(hi1, hi2)


def _apex_cos_sin(opposite: ArrayLike, b: ArrayLike, c: ArrayLike) -> _Pair:
    """Cosine and sine of the angle between sides ``b`` and ``c``, from the half slacks.

    With ``s`` the half perimeter, ``s (s - opposite) + (s - b)(s - c) = b c``, so
    ``cos = (s (s - opposite) - (s - b)(s - c)) / (b c)`` and ``sin = 2 sqrt(s (s -
    opposite)(s - b)(s - c)) / (b c)``: the law of cosines and Heron's formula in the form
    that keeps its digits near a singular triangle.  Negative half slacks (rounding, or no
    triangle) are clipped to 0: angle 0 or pi.  Zero ``b`` or ``c``: cosine 1, sine 0.
    """
    opposite, b, c = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (opposite, b, c)))
    half = np.maximum(0.5 * triangle_slacks(opposite, b, c), 0.0)
    den = 0.5 * (opposite + b + c) * half[..., 0]
    num = half[..., 1] * half[..., 2]
    regular = (b > 0) & (c > 0) & (den + num > 0)
    total = np.where(regular, den + num, 1.0)
    cos = np.where(regular, (den - num) / total, 1.0)
    sin = np.where(regular, 2.0 * np.sqrt(num * den) / total, 0.0)
    return cos, sin


def apex_cosine(opposite: ArrayLike, b: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Cosine of the angle of a triangle at the vertex between sides ``b`` and ``c``.

    Parameters
    ----------
    opposite, b, c : array_like, shape (...)
        Side opposite the vertex and the two sides at it, m.

    Returns
    -------
    ndarray, shape (...)
        ``(b^2 + c^2 - opposite^2) / (2 b c)`` clipped to ``[-1, 1]`` (sides that form no
        triangle get the clip), in half-slack form: accurate near singular triangles, and
        exactly +-1 at them.  Zero ``b`` or ``c`` (degenerate): the angle is 0, cosine 1.
    """
    return _apex_cos_sin(opposite, b, c)[0]


def apex_angle(opposite: ArrayLike, b: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Angle of a triangle at the vertex between sides ``b`` and ``c``.

    Parameters
    ----------
    opposite, b, c : array_like, shape (...)
        Side opposite the vertex and the two sides at it, m.

    Returns
    -------
    ndarray, shape (...)
        ``arccos(apex_cosine(opposite, b, c))`` in ``[0, pi]``, rad, as an ``arctan2``
        so that angles near 0 and pi keep their digits.  Zero ``b`` or ``c``: 0.
    """
    cos, sin = _apex_cos_sin(opposite, b, c)
    return np.arctan2(sin, cos)


def _check_sign(sign: ArrayLike) -> np.ndarray:
    """``sign`` as floats, or :class:`FoldInputError` if a value is not -1, 0 or 1."""
    s = np.asarray(sign, dtype=float)
    bad = s[~((s == -1.0) | (s == 0.0) | (s == 1.0))]
    if bad.size:
        raise FoldInputError(f'sign must be -1, 0 or 1, got {bad.ravel()[:3].tolist()}')
    return s


def _unit_or(v: np.ndarray, fallback: np.ndarray, tiny: ArrayLike = 0.0) -> _Pair:
    """``v / |v|`` along the last axis, ``fallback`` where ``|v| <= tiny``.

    Returns the unit vectors (shape of ``v``) and the mask (...) of rows not the fallback.
    """
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = norm > tiny
    return np.where(ok, v / np.where(ok, norm, 1.0), fallback), ok[..., 0]


def _perpendicular(v: np.ndarray, u: np.ndarray) -> _Pair:
    """Unit direction of the component of ``v`` perpendicular to the unit axis ``u`` (3-D).

    Where that component is at most ``COLLINEAR |v|`` (``v`` on the axis, or zero) a fixed
    perpendicular is returned: the coordinate axis least aligned with ``u``, made
    perpendicular.  Returns the unit vectors and the mask of rows not that fixed choice.
    """
    w = v - np.sum(v * u, axis=-1, keepdims=True) * u
    axis = np.eye(3)[np.argmin(np.abs(u), axis=-1)]
    fixed = axis - np.sum(axis * u, axis=-1, keepdims=True) * u
    fixed /= np.linalg.norm(fixed, axis=-1, keepdims=True)
    return _unit_or(w, fixed, COLLINEAR * np.linalg.norm(v, axis=-1, keepdims=True))


def place_in_plane(a: ArrayLike, b: ArrayLike, side_ab: ArrayLike, side_ac: ArrayLike,
                   side_bc: ArrayLike, sign: ArrayLike) -> np.ndarray:
    """Place vertex ``C`` of a planar triangle ``(A, B, C)`` given ``A`` and ``B``.

    Parameters
    ----------
    a, b : array_like, shape (..., 2)
        The placed vertices, m.
    side_ab, side_ac, side_bc : array_like, shape (...)
        Side lengths, m.  The angle at ``A`` comes from these three (``side_ab``, not
        ``|B - A|``); the direction of ``AB`` comes from the points.  If they disagree,
        ``|AC| = side_ac`` still holds and ``|BC|`` is off by the disagreement.
    sign : array_like, shape (...)
        Required ``sign(det[B - A, C - A])``, -1, 0 or 1 (else :class:`FoldInputError`).
        A singular triangle (sides off by rounding are clipped to singular) puts ``C`` on
        the line ``AB``; so does 0, at the foot of the altitude from ``C``.

    Returns
    -------
    ndarray, shape (..., 2)
        ``C``, m.  If ``A == B`` the direction of ``AB`` is undefined (a super-singular
        placement: ``C`` may be anywhere on the circle of radius ``side_ac``); ``+x`` is
        taken for it, and with ``side_ab == 0`` the angle at ``A`` is 0, so
        ``C = A + side_ac (1, 0)``.
    """
    s = _check_sign(sign)
    a = np.asarray(a, dtype=float)
    u = _unit_or(np.asarray(b, dtype=float) - a, _X2)[0]
    normal = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    cos, sin = _apex_cos_sin(side_bc, side_ab, side_ac)
    ac = np.asarray(side_ac, dtype=float)
    return a + (ac * cos)[..., None] * u + (ac * s * sin)[..., None] * normal


def place_in_space(o: ArrayLike, a: ArrayLike, b: ArrayLike, sq_oc: ArrayLike,
                   sq_ac: ArrayLike, sq_bc: ArrayLike, sign: ArrayLike) -> np.ndarray:
    """Place a point ``C`` in R^3 from its squared distances to placed ``O``, ``A``, ``B``.

    Trilateration in the frame ``e1 = (A - O)/|A - O|``, ``e2`` the unit component of
    ``B - O`` perpendicular to ``e1``, ``e3 = e1 x e2``; ``|A - O|`` and ``B - O`` come
    from the points.

    Parameters
    ----------
    o, a, b : array_like, shape (..., 3)
        The placed points, m.
    sq_oc, sq_ac, sq_bc : array_like, shape (...)
        Squared distances from ``C`` to ``O``, ``A``, ``B``, m^2.
    sign : array_like, shape (...)
        Required ``sign(det[A - O, B - O, C - O])``, -1, 0 or 1 (else
        :class:`FoldInputError`).  0 puts ``C`` in the plane ``OAB``, at the foot of its
        height.  A negative squared height (rounding, or distances no point meets) is 0.

    Returns
    -------
    ndarray, shape (..., 3)
        ``C``, m.  Collinear ``O``, ``A``, ``B`` (``B - O`` within ``1e-12`` rad of the
        line) leave ``C`` anywhere on a circle about the line (super-singular).  The fixed
        choice is the point of it along ``e2`` = the coordinate axis least aligned with
        ``e1``, made perpendicular: it keeps consistent distances, and the determinant is
        0 whatever ``sign``.  If ``O == A`` too, ``e1 = +x`` and ``C`` is at 0 along it.
    """
    s = _check_sign(sign)
    o = np.asarray(o, dtype=float)
    oa, ob = (np.asarray(p, dtype=float) - o for p in (a, b))
    r_o, r_a, r_b = (np.asarray(v, dtype=float) for v in (sq_oc, sq_ac, sq_bc))
    e1, apart = _unit_or(oa, _X3)
    e2, spread = _perpendicular(ob, e1)
    d = np.sum(oa * e1, axis=-1)
    i = np.sum(ob * e1, axis=-1)
    j = np.where(spread, np.sum(ob * e2, axis=-1), 1.0)
    x = np.where(apart, (r_o - r_a + d * d) / np.where(apart, 2.0 * d, 1.0), 0.0)
    y_plane = (r_o - r_b + i * i + j * j - 2.0 * i * x) / (2.0 * j)
    y = np.where(spread, y_plane, np.sqrt(np.maximum(r_o - x * x, 0.0)))
    z = s * np.sqrt(np.maximum(np.where(spread, r_o - x * x - y * y, 0.0), 0.0))
    return o + x[..., None] * e1 + y[..., None] * e2 + z[..., None] * cross(e1, e2)


def hinge_place(a: ArrayLike, b: ArrayLike, x: ArrayLike, side_ac: ArrayLike,
                side_bc: ArrayLike, dihedral: ArrayLike) -> np.ndarray:
    """Place triangle ``(A, B, C)`` in R^3 hinged on edge ``AB`` of triangle ``(A, B, X)``.

    Parameters
    ----------
    a, b, x : array_like, shape (..., 3)
        The placed points of the reference triangle, m.
    side_ac, side_bc : array_like, shape (...)
        ``|AC|`` and ``|BC|`` (lengths, not squared), m; ``|AB|`` comes from the points.
    dihedral : array_like, shape (...)
        The required :func:`dihedral` ``(a, b, x, c)``, rad: 0 folds ``C`` onto the side
        of ``X``, pi opens the two triangles into one flat quadrilateral ``A X B C``.

    Returns
    -------
    ndarray, shape (..., 3)
        ``C``, m.  Super-singular placements: if ``X`` is within ``1e-12`` rad of the
        line ``AB`` the angle is measured from a fixed perpendicular of ``AB`` (the
        coordinate axis least aligned with it); if ``A == B`` the axis is ``+x``.
    """
    a = np.asarray(a, dtype=float)
    ab_vec = np.asarray(b, dtype=float) - a
    u = _unit_or(ab_vec, _X3)[0]
    e = _perpendicular(np.asarray(x, dtype=float) - a, u)[0]
    cos, sin = _apex_cos_sin(side_bc, np.linalg.norm(ab_vec, axis=-1), side_ac)
    ac = np.asarray(side_ac, dtype=float)
    phi = np.asarray(dihedral, dtype=float)[..., None]
    off = (ac * sin)[..., None] * (np.cos(phi) * e + np.sin(phi) * cross(u, e))
    return a + (ac * cos)[..., None] * u + off


def dihedral(a: ArrayLike, b: ArrayLike, x: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Signed dihedral angle of triangles ``(A, B, X)`` and ``(A, B, C)`` about edge ``AB``.

    Parameters
    ----------
    a, b, x, c : array_like, shape (..., 3)
        Points, m.

    Returns
    -------
    ndarray, shape (...)
        The angle in ``(-pi, pi]``, rad, right-handed about ``u = (B - A)/|B - A|``, that
        carries the component of ``X - A`` perpendicular to ``u`` onto that of ``C - A``.
        0: ``C`` on the side of ``X``; pi: ``A X B C`` a flat quadrilateral, ``X`` and ``C``
        on opposite sides of ``AB``.  Degenerate (``X`` or ``C`` within ``1e-12`` rad of
        the line ``AB``: no perpendicular component): 0.  ``A == B``: the axis is ``+x``.
    """
    a = np.asarray(a, dtype=float)
    u = _unit_or(np.asarray(b, dtype=float) - a, _X3)[0]
    p, p_ok = _perpendicular(np.asarray(x, dtype=float) - a, u)
    q, q_ok = _perpendicular(np.asarray(c, dtype=float) - a, u)
    angle = np.arctan2(np.sum(u * cross(p, q), axis=-1), np.sum(p * q, axis=-1))
    return np.where(p_ok & q_ok, np.where(angle == -np.pi, np.pi, angle), 0.0)


def _squared_distances(sq: tuple) -> np.ndarray:
    """The 4x4 matrix ``D`` (..., 4, 4) of the squared distances ``(sq01, ..., sq23)``, m^2."""
    sq = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in sq))
    d = np.zeros(sq[0].shape + (4, 4))
    for (i, j), value in zip(_PAIRS, sq):
        d[..., i, j] = d[..., j, i] = value
    return d


def gram(sq01: ArrayLike, sq02: ArrayLike, sq03: ArrayLike, sq12: ArrayLike,
         sq13: ArrayLike, sq23: ArrayLike) -> np.ndarray:
    """Gram matrix of a tetrahedron from its squared edge lengths (DESIGN.md section 3).

    Parameters
    ----------
    sq01, sq02, sq03, sq12, sq13, sq23 : array_like, shape (...)
        Squared distances ``D[ij]`` between points ``i`` and ``j`` of ``0..3``, m^2.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``G[i-1][j-1] = (D[0i] + D[0j] - D[ij]) / 2`` for ``i, j`` in ``1..3``, m^2: the
        matrix of dot products of ``P(i) - P(0)``.  Points with these distances exist in
        R^3 iff ``G`` is positive semidefinite; ``det G = (6 V)^2`` with ``V`` the volume.
    """
    d = _squared_distances((sq01, sq02, sq03, sq12, sq13, sq23))
    return 0.5 * (d[..., 0, 1:, None] + d[..., 0, None, 1:] - d[..., 1:, 1:])


def gram_slacks(sq01: ArrayLike, sq02: ArrayLike, sq03: ArrayLike, sq12: ArrayLike,
                sq13: ArrayLike, sq23: ArrayLike) -> np.ndarray:
    """Eigenvalues of :func:`gram`: the complete test that a tetrahedron exists.

    Parameters
    ----------
    sq01, sq02, sq03, sq12, sq13, sq23 : array_like, shape (...)
        Squared edge lengths, m^2, as in :func:`gram`.

    Returns
    -------
    ndarray, shape (..., 3)
        The eigenvalues of ``G`` ascending, m^2.  The tetrahedron exists in R^3 iff the
        smallest is ``>= 0``; it is singular (coplanar, ``det G = 0``) iff that is 0.
    """
    return np.linalg.eigvalsh(gram(sq01, sq02, sq03, sq12, sq13, sq23))


def cayley_menger(sq01: ArrayLike, sq02: ArrayLike, sq03: ArrayLike, sq12: ArrayLike,
                  sq13: ArrayLike, sq23: ArrayLike) -> np.ndarray:
    """Cayley-Menger determinant of a tetrahedron, eq. (2) of the paper.

    The determinant of ``[[0, 1, 1, 1, 1], [1, D]]``, the 4x4 squared distances ``D``
    bordered by ones.  (Eq. (2) prints ``D(2,3)`` at row 2, column 5, for ``D(1,3)``.)

    Parameters
    ----------
    sq01, sq02, sq03, sq12, sq13, sq23 : array_like, shape (...)
        Squared edge lengths, m^2, as in :func:`gram`.

    Returns
    -------
    ndarray, shape (...)
        m^6.  Identically ``CM = 8 det G`` (:func:`gram`); for points ``det G = (6 V)^2``,
        so ``CM = 288 V^2``, ``V`` the volume.  A tetrahedron exists iff ``CM >= 0`` *given
        a face that is a Euclidean triangle* (its 2x2 Gram block is PSD, so by interlacing
        ``G`` has at most one negative eigenvalue, of the sign of ``det G``).  Without one,
        ``CM > 0`` with two negative eigenvalues and no tetrahedron is possible:
        :func:`gram_slacks` is the unconditional test.
    """
    d = _squared_distances((sq01, sq02, sq03, sq12, sq13, sq23))
    bordered = np.ones(d.shape[:-2] + (5, 5))
    bordered[..., 0, 0] = 0.0
    bordered[..., 1:, 1:] = d
    return np.linalg.det(bordered)


def tetrahedron_volume(p0: ArrayLike, p1: ArrayLike, p2: ArrayLike, p3: ArrayLike) -> np.ndarray:
    """Signed volume ``det[p1 - p0, p2 - p0, p3 - p0] / 6`` of a tetrahedron.

    Parameters
    ----------
    p0, p1, p2, p3 : array_like, shape (..., 3)
        Vertices, m.

    Returns
    -------
    ndarray, shape (...)
        Volume, m^3; positive when ``p1 - p0, p2 - p0, p3 - p0`` are right-handed.
    """
    p0 = np.asarray(p0, dtype=float)
    e1, e2, e3 = (np.asarray(p, dtype=float) - p0 for p in (p1, p2, p3))
    return np.sum(e1 * cross(e2, e3), axis=-1) / 6.0


def plane_orientation(a: ArrayLike, b: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Signed ``det[b - a, c - a]`` of a planar triangle: twice its signed area.

    Parameters
    ----------
    a, b, c : array_like, shape (..., 2)
        Vertices, m.

    Returns
    -------
    ndarray, shape (...)
        m^2; positive when ``a, b, c`` turn counter-clockwise.
    """
    a = np.asarray(a, dtype=float)
    u, v = (np.asarray(p, dtype=float) - a for p in (b, c))
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
