"""Compiled (numba) placement of loops: triangles in the plane (trilateration with a sign)
and in space (rotation about the shared edge by a dihedral angle), the maths of
:func:`fold_planner.geometry.euclidean.place_in_plane` and
:func:`~fold_planner.geometry.euclidean.hinge_place`, one tree triangle after another in
:class:`fold_planner.simplex.compiled.TreeArrays` order.

The angle at ``A`` between ``AB`` and ``AC`` has its cosine from the law of cosines and its
sine from Heron's area, so no height is a difference of squares.  Super-singular
placements (``A == B``, a reference point on the hinge) take the numpy code's fixed
directions.
"""

import math
from typing import Tuple

from numba import njit
import numpy as np

from fold_planner.simplex.compiled import TreeArrays
from fold_planner.tolerances import COLLINEAR

_jit = njit(cache=True, error_model='numpy')


@_jit
def _apex(opposite: float, b: float, c: float) -> Tuple[float, float]:
    """Cosine and sine of a triangle's angle between sides ``b`` and ``c`` (0 if either is
    0), the third side ``opposite``."""
    if b <= 0.0 or c <= 0.0:
        return 1.0, 0.0
    cos = min(1.0, max(-1.0, (b * b + c * c - opposite * opposite) / (2.0 * b * c)))
    heron = ((opposite + b + c) * (-opposite + b + c) * (opposite - b + c)
             * (opposite + b - c))
    return cos, min(1.0, 0.5 * math.sqrt(max(heron, 0.0)) / (b * c))


@_jit
def _plane(points: np.ndarray, a: int, b: int, c: int, ab: float, ac: float, bc: float,
           sign: int) -> None:
    """Place point ``c`` of planar triangle ``(a, b, c)`` on the side ``sign`` of ``AB``."""
    ux, uy = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1]
    norm = math.sqrt(ux * ux + uy * uy)
    ux, uy = (ux / norm, uy / norm) if norm > 0.0 else (1.0, 0.0)
    cos, sin = _apex(bc, ab, ac)
    sin = sin * sign
    points[c, 0] = points[a, 0] + ac * (cos * ux - sin * uy)
    points[c, 1] = points[a, 1] + ac * (cos * uy + sin * ux)


@_jit
def place_plane_batch(values: np.ndarray, signs: np.ndarray, root_edge: int,
                      root_ends: np.ndarray, order: np.ndarray, parent: np.ndarray,
                      children: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """Joint positions (count, n, 2), m, of edge lengths ``values`` (count, 2 n - 3), m,
    and signs (count, n - 2) int8 by triangle id; the root edge from the origin along +x."""
    count, n = values.shape[0], placement.shape[0] + 2
    points = np.zeros((count, n, 2))
    for s in range(count):
        points[s, root_ends[1], 0] = values[s, root_edge]
        for t in range(placement.shape[0]):
            _plane(points[s], placement[t, 0], placement[t, 1], placement[t, 2],
                   values[s, parent[t]], values[s, children[t, 0]],
                   values[s, children[t, 1]], signs[s, order[t]])
    return points


@_jit
def _frame(points: np.ndarray, a: int, b: int, ref: int) -> np.ndarray:
    """Rows: the unit hinge ``u`` (A to B), the unit perpendicular ``e`` towards the
    reference point (``ref`` < 0: the point (0, 1, 0)), and ``u x e``."""
    f = np.zeros((3, 3))
    norm = 0.0
    for k in range(3):
        f[0, k] = points[b, k] - points[a, k]
        norm += f[0, k] ** 2
    if norm > 0.0:
        f[0] /= math.sqrt(norm)
    else:
        f[0, 0] = 1.0
    size = 0.0
    for k in range(3):
        f[1, k] = (points[ref, k] if ref >= 0 else (1.0 if k == 1 else 0.0)) - points[a, k]
        size += f[1, k] ** 2
    along = f[1, 0] * f[0, 0] + f[1, 1] * f[0, 1] + f[1, 2] * f[0, 2]
    f[1] -= along * f[0]
    perp = math.sqrt(f[1, 0] ** 2 + f[1, 1] ** 2 + f[1, 2] ** 2)
    if perp <= COLLINEAR * math.sqrt(size) or perp == 0.0:      # the numpy fixed choice
        f[1] = 0.0
        f[1, np.argmin(np.abs(f[0]))] = 1.0
        f[1] -= (f[1, 0] * f[0, 0] + f[1, 1] * f[0, 1] + f[1, 2] * f[0, 2]) * f[0]
        perp = math.sqrt(f[1, 0] ** 2 + f[1, 1] ** 2 + f[1, 2] ** 2)
    f[1] /= perp
    f[2, 0] = f[0, 1] * f[1, 2] - f[0, 2] * f[1, 1]
    f[2, 1] = f[0, 2] * f[1, 0] - f[0, 0] * f[1, 2]
    f[2, 2] = f[0, 0] * f[1, 1] - f[0, 1] * f[1, 0]
    return f


@_jit
def place_space_batch(values: np.ndarray, dihedrals: np.ndarray, root_edge: int,
                      root_ends: np.ndarray, placement: np.ndarray, parent: np.ndarray,
                      children: np.ndarray, hinge: np.ndarray, reference: np.ndarray,
                      factor: np.ndarray) -> np.ndarray:
    """Joint positions (count, n, 3), m, of edge lengths ``values`` (count, 2 n - 3), m, and
    dihedral angles (count, n - 3), rad; per triangle (level order) the diagonal it turns
    about (``hinge``, -1 for the first), its reference point and the dihedral's factor
    (``placement._hinges``)."""
    count, n = values.shape[0], placement.shape[0] + 2
    points = np.zeros((count, n, 3))
    for s in range(count):
        pts = points[s]
        pts[root_ends[1], 0] = values[s, root_edge]
        for t in range(placement.shape[0]):
            a, b, c = placement[t, 0], placement[t, 1], placement[t, 2]
            f = _frame(pts, a, b, reference[t])
            ab = math.sqrt((pts[b, 0] - pts[a, 0]) ** 2 + (pts[b, 1] - pts[a, 1]) ** 2
                           + (pts[b, 2] - pts[a, 2]) ** 2)
            ac, bc = values[s, children[t, 0]], values[s, children[t, 1]]
            cos, sin = _apex(bc, ab, ac)
            phi = dihedrals[s, hinge[t]] * factor[t] if hinge[t] >= 0 else 0.0
            cp, sp = math.cos(phi), math.sin(phi)
            for k in range(3):
                pts[c, k] = pts[a, k] + ac * (cos * f[0, k] + sin * (cp * f[1, k]
                                                                     + sp * f[2, k]))
    return points


def place_loop(arrays: TreeArrays, hinges, values: np.ndarray,
               orientation: np.ndarray) -> np.ndarray:
    """The plane kernel (``hinges`` None) or the space kernel (``hinges``: per triangle in
    level order, its diagonal, reference point and factor) on any batch shape: ``values``
    (..., 2 n - 3), m, ``orientation`` signs (..., n - 2) or dihedrals (..., n - 3), rad;
    points (..., n, 2 or 3), m."""
    values, orientation = np.asarray(values, dtype=float), np.asarray(orientation)
    batch = np.broadcast_shapes(values.shape[:-1], orientation.shape[:-1])
    count = int(np.prod(batch))
    flat = [np.ascontiguousarray(np.broadcast_to(a, batch + a.shape[-1:]).reshape(
        count, a.shape[-1])) for a in (values, orientation)]
    if hinges is None:
        points = place_plane_batch(flat[0], np.sign(flat[1]).astype(np.int8),
                                   *arrays[:6])
    else:
        dihedrals = flat[1].astype(float)
        if dihedrals.shape[-1] == 0:                # n = 3: nothing to turn
            dihedrals = np.zeros((len(dihedrals), 1))
        points = place_space_batch(flat[0], dihedrals, arrays.root_edge, arrays.root_ends,
                                   arrays.placement, arrays.parent, arrays.children, *hinges)
    return points.reshape(batch + points.shape[1:])
