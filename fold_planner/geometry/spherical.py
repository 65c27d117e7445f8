"""Spherical geometry on the unit sphere.

All angles are central angles in radians.  Functions broadcast over leading
array dimensions; vectors live in the last axis (size 3).
"""

import numpy as np

from fold_planner.tolerances import COLLINEAR, SNAP

TWO_PI = 2.0 * np.pi


def spherical_sum(b1: np.ndarray, b2: np.ndarray) -> np.ndarray:
    """Spherical sum ``b1 (+) b2 = min(b1 + b2, 2 pi - (b1 + b2))``.

    Parameters
    ----------
    b1, b2 : array_like
        Central angles in ``[0, pi]``, rad.

    Returns
    -------
    ndarray
        The largest central angle a third side of a spherical triangle with
        sides ``b1`` and ``b2`` can have, in ``[0, pi]``, rad.
    """
    s = np.add(b1, b2)
    return np.minimum(s, TWO_PI - s)


def triangle_slacks(l1: np.ndarray, l2: np.ndarray, l3: np.ndarray) -> np.ndarray:
    """Slacks of the four spherical triangle inequalities.

    Parameters
    ----------
    l1, l2, l3 : array_like, shape (...)
        Side lengths (central angles, rad) of a candidate spherical triangle.

    Returns
    -------
    ndarray, shape (..., 4)
        ``[l2 + l3 - l1, l1 + l3 - l2, l1 + l2 - l3, 2 pi - l1 - l2 - l3]``.
        The sides form a spherical triangle iff all four are ``>= 0``; the
        triangle is singular (its vertices lie on one great circle) iff the
        smallest is 0.
    """
    l1, l2, l3 = np.broadcast_arrays(l1, l2, l3)
    return np.stack([l2 + l3 - l1, l1 + l3 - l2, l1 + l2 - l3, TWO_PI - l1 - l2 - l3], axis=-1)


def third_side_interval(lo1, hi1, lo2, hi2):
    """Range of the third side of a spherical triangle whose other sides vary in intervals.

    Parameters
    ----------
    lo1, hi1, lo2, hi2 : array_like
        The two known sides lie in ``[lo1, hi1]`` and ``[lo2, hi2]``, subsets
        of ``[0, pi]``, rad.

    Returns
    -------
    lo, hi : ndarray
        The third side can take exactly the values in ``[lo, hi]``: the union
        over the box of ``[|y - z|, y (+) z]``, which is connected because none
        of those intervals is empty.
    """
    lo = np.maximum(0.0, np.maximum(np.subtract(lo1, hi2), np.subtract(lo2, hi1)))
    s_lo = np.add(lo1, lo2)
    s_hi = np.add(hi1, hi2)
    hi = np.where(s_hi <= np.pi, s_hi, np.where(s_lo >= np.pi, TWO_PI - s_lo, np.pi))
    return lo, hi


def apex_angle(opposite: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Angle of a spherical triangle at the vertex between sides ``b`` and ``c``.

    Uses the half-angle formula, which stays accurate for nearly singular
    triangles (angles near 0 or pi), where the law of cosines loses half the
    digits.

    Parameters
    ----------
    opposite, b, c : array_like
        Side opposite the vertex and the two sides at it, rad.  They must form
        a spherical triangle (up to rounding).

    Returns
    -------
    ndarray
        The angle at the vertex, in ``[0, pi]``, rad.  Triangles within
        ``1e-12`` rad of singular get exactly 0 or pi.  A degenerate triangle
        with ``b`` or ``c`` equal to 0 or pi has no defined angle; 0 is
        returned there, which any placement accepts.
    """
    # half slacks (s - opposite, s - b, s - c, pi - s), s the half perimeter; within SNAP
    # of singular they are rounding of 0, and the angle comes out exactly 0 or pi
    half = 0.5 * triangle_slacks(opposite, b, c)
    half = np.where(half < SNAP, 0.0, half)
    num = np.sin(half[..., 1]) * np.sin(half[..., 2])
    den = np.sin(half[..., 3]) * np.sin(half[..., 0])
    return 2.0 * np.arctan2(np.sqrt(num), np.sqrt(den))


def central_angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Central angle between unit vectors, accurate over the whole ``[0, pi]``.

    Parameters
    ----------
    u, v : array_like, shape (..., 3)

    Returns
    -------
    ndarray, shape (...)
        Angle in rad.
    """
    return np.arctan2(np.linalg.norm(cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def unit(v: np.ndarray) -> np.ndarray:
    """Normalise vectors along the last axis (shape kept)."""
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Cross product along the last axis (size 3), cheaper than ``np.cross`` on small batches."""
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    out[..., 0] = u1 * v2 - u2 * v1
    out[..., 1] = u2 * v0 - u0 * v2
    out[..., 2] = u0 * v1 - u1 * v0
    return out


def _tangent_towards(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Unit tangent at ``a`` pointing along the great circle towards ``b``.

    When ``b`` is ``a`` or its antipode the direction is undefined; a fixed
    tangent is chosen so that placement stays well defined.
    """
    t = b - np.sum(a * b, axis=-1, keepdims=True) * a
    norm = np.sqrt(np.sum(t * t, axis=-1, keepdims=True))
    degenerate = norm <= COLLINEAR
    if not np.any(degenerate):
        return t / norm
    axis = np.where(np.abs(a[..., :1]) < 0.9, np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    fallback = unit(axis - np.sum(a * axis, axis=-1, keepdims=True) * a)
    return np.where(degenerate, fallback, t / np.where(degenerate, 1.0, norm))


def place_third_vertex(a, b, side_ab, side_ac, side_bc, sign):
    """Place vertex ``C`` of a spherical triangle ``(A, B, C)`` given ``A`` and ``B``.

    Parameters
    ----------
    a, b : ndarray, shape (..., 3)
        Unit vectors of the placed vertices.
    side_ab, side_ac, side_bc : ndarray, shape (...)
        Central angles of the three sides, rad.
    sign : ndarray, shape (...)
        Required ``sign(det[A, B, C])``; 0 for a singular triangle (either
        side gives the same point then).

    Returns
    -------
    ndarray, shape (..., 3)
        Unit vector of ``C``.
    """
    theta = apex_angle(side_bc, side_ab, side_ac) * np.where(np.asarray(sign) < 0, -1.0, 1.0)
    t = _tangent_towards(a, b)
    w = cross(a, t)
    ca = np.cos(side_ac)[..., None]
    sa = np.sin(side_ac)[..., None]
    return ca * a + sa * (np.cos(theta)[..., None] * t + np.sin(theta)[..., None] * w)
