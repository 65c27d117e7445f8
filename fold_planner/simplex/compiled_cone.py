"""Compiled (numba) placement of Approach One's tetrahedra: trilateration in R^3 from the
apex, the maths of :func:`fold_planner.geometry.euclidean.place_in_space` with ``O`` at the
origin, one tree triangle after another (:class:`fold_planner.simplex.compiled.TreeArrays`
order).

The new point ``C`` of tetrahedron ``(O, A, B, C)`` is ``alpha A + beta B + gamma A x B``:
``C.A`` and ``C.B`` follow from the squared distances, so ``(alpha, beta)`` solve the
2x2 Gram system of ``A, B``, and ``|C|^2 = r_C^2`` leaves ``gamma^2``; the sign of
``gamma`` is ``sign(det[A, B, C])``.  Where ``A`` and ``B`` are parallel (creases that
coincide or oppose: super-singular, refused by ``forward``) ``C`` is placed on their line.
"""

import math

from numba import njit
import numpy as np

from fold_planner.simplex.compiled import TreeArrays
from fold_planner.tolerances import COLLINEAR

_jit = njit(cache=True, error_model='numpy')


@_jit
def _trilaterate(points: np.ndarray, a: int, b: int, c: int, sq_oc: float, sq_ac: float,
                 sq_bc: float, sign: int) -> None:
    """Place point ``c`` from ``a`` and ``b`` (rows of ``points``, m) and its squared
    distances to the origin, ``a`` and ``b`` (m^2), on the side ``sign`` of plane O A B."""
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    aa, bb = ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz
    ab = ax * bx + ay * by + az * bz
    p, q = 0.5 * (sq_oc + aa - sq_ac), 0.5 * (sq_oc + bb - sq_bc)
    wx, wy, wz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    ww = wx * wx + wy * wy + wz * wz
    if ww <= COLLINEAR * COLLINEAR * aa * bb:
        alpha, beta, gamma = p / aa, 0.0, 0.0
    else:
        alpha, beta = (p * bb - q * ab) / ww, (q * aa - p * ab) / ww
        g2 = (sq_oc - alpha * p - beta * q) / ww
        gamma = math.sqrt(g2) if g2 > 0.0 and sign != 0 else 0.0
        gamma = -gamma if sign < 0 else gamma
    points[c, 0] = alpha * ax + beta * bx + gamma * wx
    points[c, 1] = alpha * ay + beta * by + gamma * wy
    points[c, 2] = alpha * az + beta * bz + gamma * wz


@_jit
def place_cone_batch(values: np.ndarray, signs: np.ndarray, radii: np.ndarray,
                     root_edge: int, root_ends: np.ndarray, order: np.ndarray,
                     parent: np.ndarray, children: np.ndarray,
                     placement: np.ndarray) -> np.ndarray:
    """Points (count, n, 3), m, of squared edge lengths ``values`` (count, 2 n - 3), m^2,
    and signs (count, n - 2) int8 by triangle id, points at ``radii`` (n,) from the apex;
    the root edge's ``u`` on ``+z``, its ``v`` in the x-z plane (``placement.place``)."""
    count, n = values.shape[0], placement.shape[0] + 2
    points = np.zeros((count, n, 3))
    u, v = root_ends[0], root_ends[1]
    for s in range(count):
        pts = points[s]
        cos = (radii[u] ** 2 + radii[v] ** 2 - values[s, root_edge]) / (2 * radii[u] * radii[v])
        cos = min(1.0, max(-1.0, cos))
        pts[u, 2] = radii[u]
        pts[v, 0], pts[v, 2] = radii[v] * math.sqrt(1.0 - cos * cos), radii[v] * cos
        for t in range(placement.shape[0]):
            c = placement[t, 2]
            _trilaterate(pts, placement[t, 0], placement[t, 1], c, radii[c] ** 2,
                         values[s, children[t, 0]], values[s, children[t, 1]],
                         signs[s, order[t]])
    return points


def place_cone(arrays: TreeArrays, radii: np.ndarray, values: np.ndarray,
               signs: np.ndarray) -> np.ndarray:
    """:func:`place_cone_batch` of any batch shape: ``values`` (..., 2 n - 3) m^2, ``signs``
    (..., n - 2); points (..., n, 3), m."""
    values, signs = np.asarray(values, dtype=float), np.asarray(signs)
    batch = np.broadcast_shapes(values.shape[:-1], signs.shape[:-1])
    values = np.broadcast_to(values, batch + values.shape[-1:])
    signs = np.broadcast_to(signs, batch + signs.shape[-1:])
    flat_values = np.ascontiguousarray(values.reshape(-1, values.shape[-1]))
    flat_signs = np.ascontiguousarray(np.sign(signs.reshape(-1, signs.shape[-1])), np.int8)
    points = place_cone_batch(flat_values, flat_signs, np.ascontiguousarray(radii, float),
                              arrays.root_edge, arrays.root_ends, arrays.order, arrays.parent,
                              arrays.children, arrays.placement)
    return points.reshape(batch + points.shape[1:])
