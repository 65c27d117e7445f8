"""Compiled (numba) kernels of the spherical kind: simplex placement (the draws of its
DStretch are in :mod:`fold_planner.simplex.compiled_draws`).

The numpy code's maths on plain arrays, equal to rounding (about 1e-15 rad a triangle):
:func:`place_levels` / :func:`place_fan` /
:func:`crease_directions` are ``kinematics.place_tree`` / ``_place_fan`` /
``crease_directions``.  Placement turns by the half-angle formula's apex angle
(``spherical.apex_angle``, same snapping) through its cosine and sine, with no ``atan2``;
the fan composes these turns and takes its half-slack sines from those of the half sides
(addition formulas) or, within ``TAYLOR`` of 0 or pi, a Taylor series.  Triangles go in
level order (:class:`TreeArrays`).  Kernels are cached on disk, check no bounds and do
no whole-array arithmetic (it takes numba seconds to compile): pass C-contiguous float64
lengths and uniforms, int64 ids and int8 signs (another dtype or layout compiles again).
"""

import math
from typing import NamedTuple, Optional, Tuple

from numba import njit
import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.simplex.construction_tree import ConstructionTree

#: rad: half slacks below this are 0 (a triangle this close to singular has angles of
#: exactly 0 or pi), as in ``spherical.apex_angle``.
SNAP = 1e-12
TANGENT_FLOOR = 1e-12     #: norm of an undefined tangent (``spherical._tangent_towards``)
#: rad: half slacks within this of 0 or pi take their sine from a Taylor series (relative
#: error 2e-16); beyond, the addition formulas' 1e-15 absolute error is 4e-15 relative.
TAYLOR = 0.25
TWO_PI = 2.0 * math.pi
_INT8 = np.dtype(np.int8)
_PI_LO = 1.2246467991473532e-16                    # pi - float(pi)
_S3, _S5, _S7, _S9, _S11 = -1 / 6, 1 / 120, -1 / 5040, 1 / 362880, -1 / 39916800

_jit = njit(cache=True, error_model='numpy')       # numpy semantics: x / 0 is inf or nan


class TreeArrays(NamedTuple):
    """A construction tree as the kernels' arrays (int64), triangles in level order:
    ``root_edge``, its vertices ``root_ends`` (2,) (``u`` at ``+z``, ``v`` in the x-z plane),
    the triangle ids ``order`` (n - 2,) and their ``parent`` (n - 2,), ``children`` (n - 2,
    2) (``AC``, ``BC``), ``placement`` (n - 2, 3) (``A, B, C``); ``fan`` for ``fan:K``:
    ``(K, spokes, tris)``, edges ``{K, K + m}`` (n - 1,), triangles ``(K, K + m, K + m + 1)``
    (n - 2,), ``m = 1, 2, ..`` mod n; else None."""

    root_edge: int
    root_ends: np.ndarray
    order: np.ndarray
    parent: np.ndarray
    children: np.ndarray
    placement: np.ndarray
    fan: Optional[Tuple[int, np.ndarray, np.ndarray]]


def tree_arrays(tree: ConstructionTree) -> TreeArrays:
    """The kernels' arrays of ``tree`` (:class:`TreeArrays`)."""
    order = np.concatenate(tree.levels).astype(np.int64)
    fan = None if tree.fan_anchor is None else (
        int(tree.fan_anchor), *(a.astype(np.int64) for a in tree.fan_spokes[1:]))
    ids = [np.ascontiguousarray(a[order], dtype=np.int64)
           for a in (tree.parent_edge, tree.child_edges, tree.placement)]
    return TreeArrays(int(tree.root_edge), np.array(tree.edge_endpoints(tree.root_edge)),
                      order, *ids, fan)


def fan_table(sector_angles: np.ndarray) -> np.ndarray:
    """``(alpha, sin(alpha / 2), cos(alpha / 2))`` per sector, shape (n, 3), for
    :func:`place_fan` (one sine and cosine less per crease); ``sector_angles`` rad."""
    alpha = np.asarray(sector_angles, dtype=float)
    return np.ascontiguousarray(np.stack([alpha, np.sin(0.5 * alpha), np.cos(0.5 * alpha)], -1))


@_jit
def _turn(num: float, den: float, sign: int) -> Tuple[float, float]:
    """``cos``, ``sin`` of ``+-2 atan2(sqrt(num), sqrt(den))`` (minus where ``sign < 0``);
    ``(1, 0)`` where both are 0 (``apex_angle``'s 0 for a side at 0 or pi)."""
    total = num + den
    if total == 0.0:
        return 1.0, 0.0
    inv = 1.0 / total
    sine = 2.0 * math.sqrt(num * den) * inv
    return (den - num) * inv, -sine if sign < 0 else sine


@_jit
def _taylor_sin(h: float) -> float:
    """``sin h`` for ``|h| <= TAYLOR`` to degree 11 (Estrin's scheme), relative 2e-16."""
    q = h * h
    return h + (h * q) * ((_S3 + q * _S5) + (q * q) * ((_S7 + q * _S9) + (q * q) * _S11))


@_jit
def _half_sin(half: float, formula: float) -> float:
    """``sin`` of a half slack ``half`` (rad, snapped below ``SNAP``): ``formula`` (its
    value from the addition formulas) unless ``half`` is within ``TAYLOR`` of 0 or pi."""
    if half < SNAP:
        return 0.0
    if half < TAYLOR:
        return _taylor_sin(half)
    if half > math.pi - TAYLOR:
        return _taylor_sin((math.pi - half) + _PI_LO)
    return formula


@_jit
def _apex_turn(opposite: float, b: float, c: float, sign: int) -> Tuple[float, float]:
    """``cos``, ``sin`` of the signed ``apex_angle(opposite, b, c)`` (sides rad)."""
    h0, h1 = 0.5 * ((b + c) - opposite), 0.5 * ((opposite + c) - b)
    h2, h3 = 0.5 * ((opposite + b) - c), 0.5 * (((TWO_PI - opposite) - b) - c)
    return _turn(_half_sin(h1, math.sin(h1)) * _half_sin(h2, math.sin(h2)),
                 _half_sin(h3, math.sin(h3)) * _half_sin(h0, math.sin(h0)), sign)


@_jit
def _half_turn(a: float, b: float, c: float, sa: float, ca: float, sb: float, cb: float,
               sc: float, cc: float, sign: int) -> Tuple[float, float]:
    """:func:`_apex_turn` (sides rad) from ``sin``, ``cos`` of ``A, B, C = a/2, b/2, c/2``
    (``sa, ca, ..``): half slacks ``B + C - A``, ``A -+ (B - C)``, ``pi - (A + B + C)``."""
    s_bc, c_bc = sb * cc + cb * sc, cb * cc - sb * sc
    s_d, c_d = sb * cc - cb * sc, cb * cc + sb * sc
    num = (_half_sin(0.5 * ((a + c) - b), sa * c_d - ca * s_d)
           * _half_sin(0.5 * ((a + b) - c), sa * c_d + ca * s_d))
    den = (_half_sin(0.5 * (((TWO_PI - a) - b) - c), s_bc * ca + c_bc * sa)
           * _half_sin(0.5 * ((b + c) - a), s_bc * ca - c_bc * sa))
    return _turn(num, den, sign)


@_jit
def _normalise(v: np.ndarray) -> None:
    """Scale the 3-vector ``v`` to unit length in place."""
    norm = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    for k in range(3):
        v[k] /= norm


@_jit
def _tangent(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Unit tangent at ``a`` towards ``b`` into ``out`` (shape (3,)), with the fixed
    fallback of ``spherical._tangent_towards`` where ``b`` is ``+-a``."""
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    for k in range(3):
        out[k] = b[k] - dot * a[k]
    if math.sqrt(out[0] ** 2 + out[1] ** 2 + out[2] ** 2) <= TANGENT_FLOOR:
        axis = 0 if abs(a[0]) < 0.9 else 1
        for k in range(3):
            out[k] = (1.0 if k == axis else 0.0) - a[axis] * a[k]
    _normalise(out)


@_jit
def _cross(u: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
    """``u x v`` into ``out`` (all shape (3,))."""
    out[0] = u[1] * v[2] - u[2] * v[1]
    out[1] = u[2] * v[0] - u[0] * v[2]
    out[2] = u[0] * v[1] - u[1] * v[0]


@_jit
def _place_third(points: np.ndarray, a: int, b: int, c: int, side_ab: float,
                 side_ac: float, side_bc: float, sign: int, scratch: np.ndarray) -> None:
    """``spherical.place_third_vertex``: ``points[c]`` from ``points[a]``, ``points[b]``
    (``points`` shape (n, 3), sides rad, ``scratch`` shape (2, 3))."""
    ct, st = _apex_turn(side_bc, side_ab, side_ac, sign)
    pa, t, w = points[a], scratch[0], scratch[1]
    _tangent(pa, points[b], t)
    _cross(pa, t, w)
    ca, sa = math.cos(side_ac), math.sin(side_ac)
    for k in range(3):
        points[c, k] = ca * pa[k] + sa * (ct * t[k] + st * w[k])


@_jit
def base_frame_batch(points: np.ndarray, base_panel: int) -> None:
    """``kinematics.to_base_frame`` in place: ``P[base]`` to ``+x``, its panel's normal
    ``P[base] x P[base + 1]`` to ``+z``; ``points`` shape (count, n, 3), unit vectors."""
    n, frame = points.shape[1], np.empty((3, 3))    # rows: the frame's x, y, z
    for s in range(points.shape[0]):
        for k in range(3):
            frame[0, k] = points[s, base_panel, k]
        _cross(frame[0], points[s, (base_panel + 1) % n], frame[2])
        _normalise(frame[2])
        _cross(frame[2], frame[0], frame[1])
        for i in range(n):
            p0, p1, p2 = points[s, i, 0], points[s, i, 1], points[s, i, 2]
            for k in range(3):
                points[s, i, k] = p0 * frame[k, 0] + p1 * frame[k, 1] + p2 * frame[k, 2]


@_jit
def place_levels_batch(lengths: np.ndarray, signs: np.ndarray, root_edge: int,
                       root_ends: np.ndarray, order: np.ndarray, parent: np.ndarray,
                       children: np.ndarray, placement: np.ndarray,
                       base_panel: int) -> np.ndarray:
    """``kinematics.place_tree`` of ``lengths`` (count, 2 n - 3) rad and ``signs``
    (count, n - 2) int8 by triangle id (the rest :class:`TreeArrays`): crease directions
    (count, n, 3) in the frame of panel ``base_panel``, or of the placement if it is -1."""
    count, n = lengths.shape[0], placement.shape[0] + 2
    points, scratch = np.zeros((count, n, 3)), np.empty((2, 3))
    for s in range(count):
        pts, root = points[s], lengths[s, root_edge]
        pts[root_ends[0], 2] = 1.0
        pts[root_ends[1], 0], pts[root_ends[1], 2] = math.sin(root), math.cos(root)
        for t in range(placement.shape[0]):
            _place_third(pts, placement[t, 0], placement[t, 1], placement[t, 2],
                         lengths[s, parent[t]], lengths[s, children[t, 0]],
                         lengths[s, children[t, 1]], signs[s, order[t]], scratch)
    if base_panel >= 0:
        base_frame_batch(points, base_panel)
    return points


@_jit
def place_fan_batch(lengths: np.ndarray, signs: np.ndarray, anchor: int, spokes: np.ndarray,
                    tris: np.ndarray, table: np.ndarray, base_panel: int) -> np.ndarray:
    """``kinematics._place_fan``: ``P[K] = +z``, ``P[K + m]`` at its spoke's polar angle and
    the composed turns of the triangles before it; ``anchor, spokes, tris``:
    ``TreeArrays.fan``, ``table``: :func:`fan_table` (n, 3) or (0, 3) (used where its
    angle is the sector's), the rest as for :func:`place_levels_batch`."""
    count, n = lengths.shape[0], spokes.shape[0] + 1
    points = np.zeros((count, n, 3))
    for s in range(count):
        points[s, anchor, 2] = 1.0
        cp, sp, sb, cb, prev, v = 1.0, 0.0, 0.0, 1.0, 0.0, anchor
        for m in range(n - 1):
            d = lengths[s, spokes[m]]
            sc, cc = math.sin(0.5 * d), math.cos(0.5 * d)
            if m > 0:                               # triangle (K, v, v + 1), v = K + m
                a = lengths[s, v]
                if v < table.shape[0] and table[v, 0] == a:     # the table's sector
                    sa, ca = table[v, 1], table[v, 2]
                else:
                    sa, ca = math.sin(0.5 * a), math.cos(0.5 * a)
                ct, st = _half_turn(a, prev, d, sa, ca, sb, cb, sc, cc, signs[s, tris[m - 1]])
                cp, sp = cp * ct - sp * st, sp * ct + cp * st
            v = v + 1 if v + 1 < n else 0
            sd = 2.0 * sc * cc                      # sin d, then cos d
            points[s, v, 0], points[s, v, 1] = sd * cp, sd * sp
            points[s, v, 2] = (cc - sc) * (cc + sc)
            sb, cb, prev = sc, cc, d
    if base_panel >= 0:
        base_frame_batch(points, base_panel)
    return points


def _as_batch(lengths, signs, n: int) -> Tuple[Tuple[int, ...], np.ndarray, np.ndarray]:
    """Batch shape and 2-d C arrays of ``lengths`` (..., 2 n - 3) and ``signs`` (..., n - 2)
    broadcast and flattened (signs as int8)."""
    lengths, signs = np.asarray(lengths, dtype=float), np.asarray(signs)
    if lengths.shape[-1:] != (2 * n - 3,) or signs.shape[-1:] != (n - 2,):
        raise FoldInputError(f'lengths, signs: shapes {lengths.shape}, {signs.shape} must end '
                             f'in {2 * n - 3} and {n - 2} for {n} creases')
    signs = signs if signs.dtype == _INT8 else np.sign(signs).astype(np.int8)
    batch = lengths.shape[:-1]
    if batch != signs.shape[:-1]:
        batch = np.broadcast_shapes(batch, signs.shape[:-1])
        lengths, signs = (np.broadcast_to(a, batch + a.shape[-1:]) for a in (lengths, signs))
    return batch, *(np.ascontiguousarray(a.reshape(-1, a.shape[-1])) for a in (lengths, signs))


def _placed(arrays: TreeArrays, lengths, signs, base_panel: int,
            table: Optional[np.ndarray]) -> np.ndarray:
    """The fan or level kernel on ``lengths`` (..., 2 n - 3), rad, and ``signs`` (..., n - 2)
    broadcast and flattened to 2-d C arrays (signs as int8); shape (..., n, 3)."""
    n = len(arrays.order) + 2
    if type(lengths) is np.ndarray and type(signs) is np.ndarray and lengths.ndim == 1 \
            and signs.ndim == 1 and lengths.dtype == np.float64 and signs.dtype == _INT8 \
            and lengths.flags.c_contiguous and signs.flags.c_contiguous \
            and len(lengths) == 2 * n - 3 and len(signs) == n - 2:
        batch, lengths, signs = (), lengths.reshape(1, -1), signs.reshape(1, -1)  # one, as is
    else:
        batch, lengths, signs = _as_batch(lengths, signs, n)
    if arrays.fan is None:
        points = place_levels_batch(lengths, signs, *arrays[:6], base_panel)
    else:
        table = np.empty((0, 3)) if table is None else table
        points = place_fan_batch(lengths, signs, *arrays.fan, table, base_panel)
    return points.reshape(batch + points.shape[1:])


def place_levels(arrays: TreeArrays, lengths, signs) -> np.ndarray:
    """``kinematics.place_tree`` compiled: ``lengths`` (..., 2 n - 3) rad, ``signs``
    (..., n - 2); crease directions (..., n, 3) in the placement frame."""
    return _placed(arrays._replace(fan=None), lengths, signs, -1, None)


def place_fan(arrays: TreeArrays, lengths, signs,
              table: Optional[np.ndarray] = None) -> np.ndarray:
    """``kinematics._place_fan`` compiled, ``table`` (:func:`fan_table`) optional; shapes
    as :func:`place_levels`."""
    if arrays.fan is None:
        raise FoldInputError('tree: fan placement needs a fan:K tree')
    return _placed(arrays, lengths, signs, -1, table)


def crease_directions(arrays: TreeArrays, lengths, signs, base_panel: int = 0,
                      table: Optional[np.ndarray] = None) -> np.ndarray:
    """``kinematics.crease_directions`` compiled: fan placement (with ``table``) for a fan,
    else level placement, in the frame of panel ``base_panel``; shape (..., n, 3)."""
    n = len(arrays.order) + 2
    if not -n <= base_panel < n:
        raise FoldInputError(f'base_panel: {base_panel} is not a panel index in [0, {n - 1}]')
    return _placed(arrays, lengths, signs, base_panel % n, table)
