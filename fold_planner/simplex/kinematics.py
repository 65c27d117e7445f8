"""Forward kinematics by simplex placement, parameters from poses, fold angles, panel frames.

Crease directions ``P`` have shape ``(..., n, 3)`` (unit vectors from the
apex).  Outputs of :func:`crease_directions` are expressed in the base
panel's frame (DESIGN.md section 2): ``P[base]`` is ``+x`` and the base
panel's normal is ``+z``, which fixes the rigid motion.

**Fold angles from the triangles alone** (:class:`CreaseAngles`, for inverse kinematics).
The tree triangles that contain crease ``v`` form a fan round ``P[v]`` from the arc
towards ``P[v + 1]`` to the arc towards ``P[v - 1]``.  Triangle ``t = (i, j, k)``
(``i < j < k``, counter-clockwise) turns about ``+P[v]`` by ``s_t theta_t(v)``: its
interior angle at ``P[v]`` (``[0, pi]``, half-angle formula) times its sign
``s_t = sign(det[P[i], P[j], P[k]])`` (the rotation of ``(i, j, k)`` starting at ``v`` has
the same determinant).  The normals of panels ``v - 1`` and ``v`` are the tangents towards
``P[v - 1]`` and ``P[v + 1]`` turned by ``-pi / 2`` and ``+pi / 2``, so (DESIGN.md section 2)::

    rho[v] = wrap(pi - A[v]),    A[v] = sum over triangles t containing v of s_t theta_t(v).

No placement is needed.  An ear ``(v - 1, v, v + 1)`` gives ``rho[v] = pi - s theta``: its
sign is the sign of ``rho[v]``, and ``v`` is fully folded (``theta = 0``) exactly when the
ear is singular with its diagonal at ``|alpha[v - 1] - alpha[v]|``.  For a triangle with
sides ``a, b, c`` opposite the angles ``A, B, C`` (spherical law of cosines)::

    dA/da = sin a / (sin b sin c sin A),  dA/db = -cos C dA/da,  dA/dc = -cos B dA/da,

so a fold angle depends on the diagonals of the triangles at its crease only, and near a
singular triangle (``sin A -> 0``) like the square root of the slack.
"""

from typing import Optional, Sequence, Tuple

import numpy as np
import scipy.sparse

from fold_planner.geometry.spherical import (apex_angle, central_angle, cross,
                                             place_third_vertex, unit)
from fold_planner.simplex import kernels
from fold_planner.simplex.construction_tree import ConstructionTree
from fold_planner.tolerances import SNAP

#: Half slacks (s - jk, s - ik, s - ij, pi - s) = sides (ij, jk, ik) @ _HALF_SLACKS + offset.
_HALF_SLACKS = 0.5 * np.array([[1.0, 1.0, -1.0, -1.0], [-1.0, 1.0, 1.0, -1.0],
                               [1.0, -1.0, 1.0, -1.0]])
_HALF_OFFSET = np.array([0.0, 0.0, 0.0, np.pi])
#: Slot of the side opposite vertex position q (sides are (i, j), (j, k), (i, k)).
_OPPOSITE_SIDE = np.array([1, 2, 0])
#: For angle position q and side slot s: the vertex at the far end of side s from q
#: (its angle is the one whose cosine multiplies dA/d(side)); -1 for the opposite side.
_FAR = np.array([[1, -1, 2], [0, 2, -1], [-1, 1, 0]])
#: Difference step of the second derivatives of the triangles' angles, rad.
_PROBE = 1e-7


def place_tree(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Simplex placement over any tree, one level at a time.

    Parameters
    ----------
    lengths : ndarray, shape (..., 2 n - 3)
        Edge lengths by edge id, rad.
    signs : ndarray, shape (..., n - 2)

    Returns
    -------
    ndarray, shape (..., n, 3)
        Crease directions in the placement frame (root edge in the x-z plane).
    """
    batch = lengths.shape[:-1]
    points = np.zeros(batch + (tree.n, 3))
    u, v = tree.edge_endpoints(tree.root_edge)
    root = lengths[..., tree.root_edge]
    points[..., u, 2] = 1.0
    points[..., v, 0] = np.sin(root)
    points[..., v, 2] = np.cos(root)
    for level in tree.levels:
        a, b, c = tree.placement[level].T
        ac, bc = tree.child_edges[level].T
        points[..., c, :] = place_third_vertex(
            points[..., a, :], points[..., b, :], lengths[..., tree.parent_edge[level]],
            lengths[..., ac], lengths[..., bc], signs[..., level])
    return points


def _place_fan(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Simplex placement of ``fan:K`` by cumulative apex angles at ``K`` (vectorised)."""
    n, k = tree.n, tree.fan_anchor
    others, spokes, tri = tree.fan_spokes
    d = lengths[..., spokes]                                 # (..., n - 1)
    theta = apex_angle(lengths[..., others[:-1]], d[..., :-1], d[..., 1:])
    theta = theta * np.where(signs[..., tri] < 0, -1.0, 1.0)
    phi = np.concatenate([np.zeros(d.shape[:-1] + (1,)), np.cumsum(theta, axis=-1)], axis=-1)
    points = np.zeros(d.shape[:-1] + (n, 3))
    points[..., k, 2] = 1.0
    sin_d = np.sin(d)
    points[..., others, 0] = sin_d * np.cos(phi)
    points[..., others, 1] = sin_d * np.sin(phi)
    points[..., others, 2] = np.cos(d)
    return points


def panel_normals(points: np.ndarray) -> np.ndarray:
    """Unit normal ``P[i] x P[i+1]`` of every panel, shape (..., n, 3)."""
    return unit(cross(points, np.roll(points, -1, axis=-2)))


def panel_frames(points: np.ndarray) -> np.ndarray:
    """Panel frames: columns ``x = P[i]``, ``y = z x x``, ``z`` = normal; shape (..., n, 3, 3)."""
    z = panel_normals(points)
    return np.stack([points, cross(z, points), z], axis=-1)


def to_base_frame(points: np.ndarray, base_panel: int = 0) -> np.ndarray:
    """Express crease directions in the frame of panel ``base_panel``; shape kept."""
    frame = panel_frames(points[..., [base_panel, (base_panel + 1) % points.shape[-2]], :])
    return points @ frame[..., 0, :, :]


def crease_directions(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray,
                      base_panel: int = 0) -> np.ndarray:
    """Forward kinematics: crease directions from edge lengths and signs.

    Parameters
    ----------
    tree : ConstructionTree
    lengths : ndarray, shape (..., 2 n - 3)
        Sector angles then diagonals, rad (``DStretch.lengths``).
    signs : ndarray, shape (..., n - 2)
        Orientation signs; singular triangles may carry any sign.
    base_panel : int
        Panel whose frame the result is expressed in.

    Returns
    -------
    ndarray, shape (..., n, 3)
    """
    if kernels.compiled_for(tree.n):
        sides = np.asarray(lengths).reshape(-1, 2 * tree.n - 3)[0, :tree.n]
        return kernels.crease_directions(tree, lengths, signs, base_panel, sides)
    return numpy_crease_directions(tree, lengths, signs, base_panel)


def numpy_crease_directions(tree: ConstructionTree, lengths: np.ndarray, signs: np.ndarray,
                            base_panel: int = 0) -> np.ndarray:
    """:func:`crease_directions` in numpy at any size (the compiled kernels' reference)."""
    place = _place_fan if tree.fan_anchor is not None else place_tree
    return to_base_frame(place(tree, lengths, np.asarray(signs)), base_panel)


def fold_angles(points: np.ndarray) -> np.ndarray:
    """Fold angle of every crease, shape (..., n), rad in ``(-pi, pi]``.

    ``rho[i]`` rotates the normal of panel ``i - 1`` about ``+P[i]`` onto the
    normal of panel ``i``; 0 is unfolded.
    """
    normal = panel_normals(points)
    prev = np.roll(normal, 1, axis=-2)
    return np.arctan2(np.sum(cross(prev, normal) * points, axis=-1),
                      np.sum(prev * normal, axis=-1))


def edge_lengths(tree: ConstructionTree, points: np.ndarray) -> np.ndarray:
    """Central angles of all edges of the tree from crease directions, shape (..., 2 n - 3)."""
    ends = tree.edge_ends
    return central_angle(points[..., ends[:, 0], :], points[..., ends[:, 1], :])


def triangle_determinants(tree: ConstructionTree, points: np.ndarray) -> np.ndarray:
    """``det[P[i], P[j], P[k]]`` of every tree triangle, shape (..., n - 2)."""
    p = points[..., tree.triangles, :]                        # (..., n - 2, 3, 3)
    return np.sum(p[..., 0, :] * cross(p[..., 1, :], p[..., 2, :]), axis=-1)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into ``(-pi, pi]``, shape kept."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def ear_pin(fold, crease: int, target: float) -> Optional[Tuple[int, float, int]]:
    """``(diagonal, value, ear)`` meeting ``|rho[crease]| = |target|`` (rad), or None (no ear)."""
    tree, n = fold.tree, fold.n
    before, after = (crease - 1) % n, (crease + 1) % n
    try:
        ear = tree.triangle_of(before, crease, after)
        edge = tree.edge_id(before, after)
    except KeyError:
        return None
    if edge < n:
        return None
    a, b = fold.sector_angles[before], fold.sector_angles[crease]
    if abs(target) == np.pi:
        value = abs(a - b)
    else:                                   # haversine law of cosines, theta = pi - |t|
        hav = np.sin(0.5 * (a - b)) ** 2 + np.sin(a) * np.sin(b) * np.cos(0.5 * abs(target)) ** 2
        value = 2.0 * np.arcsin(np.sqrt(min(hav, 1.0)))
    return edge - n, value, ear


class CreaseAngles:
    """Fold angles of some creases as functions of the shape parameters and signs.

    Parameters
    ----------
    fold : SingleVertexFold
    creases : sequence of distinct int, length m
        Creases whose fold angles are wanted, in the order of the outputs.

    Attributes
    ----------
    triangles : ndarray of int, shape (T,)
        The tree triangles at the creases: only their signs matter.

    Notes
    -----
    Memory is O(n + m): incidences ``(crease row, tree triangle, position)`` are listed by
    crease, and Jacobians and Hessians are scipy.sparse.
    """

    def __init__(self, fold, creases: Sequence[int]) -> None:
        tree = fold.tree
        self.fold, self.n, self.dof = fold, tree.n, fold.dof
        self.creases = np.asarray(creases, dtype=int).reshape(-1)
        row_of = np.full(self.n, -1)
        row_of[self.creases] = np.arange(len(self.creases))
        rows = row_of[tree.triangles]                                # (n - 2, 3)
        tri, pos = np.nonzero(rows >= 0)
        row = rows[tri, pos]
        order = np.lexsort((pos, tri, row))
        self._row, self._tri, self._pos = row[order], tri[order], pos[order]
        self._starts = np.flatnonzero(np.diff(self._row, prepend=-1) > 0)
        self.triangles, local = np.unique(self._tri, return_inverse=True)
        self._local = local.reshape(-1)             # index of the triangle in self.triangles
        self._edges = tree.triangle_edges[self.triangles]
        slot_edges = self._edges[self._local]                       # (K, 3)
        self._diag = slot_edges >= self.n
        self._slot_cols = slot_edges - self.n

    def table(self) -> dict:
        """The incidence table, for stacking many vertices: ``edges`` (T, 3) tree edges of
        the triangles used; per incidence (K,) ``local`` (its triangle among them), ``pos``
        (its corner), ``tri`` (its tree triangle), ``row`` (its crease among the outputs);
        ``starts`` (m,) where each output's incidences begin; ``diag`` and ``cols`` (K, 3)
        which sides of the incidence's triangle are diagonals, and which."""
        return {'edges': self._edges, 'local': self._local, 'pos': self._pos,
                'tri': self._tri, 'row': self._row, 'starts': self._starts,
                'diag': self._diag, 'cols': self._slot_cols}

    def _lengths(self, beta: np.ndarray) -> np.ndarray:
        """Sides of the triangles, shape (..., T, 3): (i, j), (j, k), (i, k), rad."""
        return self.fold.stretch.lengths(beta)[..., self._edges]

    @staticmethod
    def corner_angles(sides: np.ndarray) -> np.ndarray:
        """Interior angles at ``i``, ``j``, ``k`` of triangles with these sides, rad.

        The half-angle formula of :func:`~fold_planner.geometry.spherical.apex_angle` for the
        three angles at once (they share the half slacks ``s - a`` .. ``pi - s``), with
        its snap: half slacks below ``SNAP`` are 0, so a triangle that close to
        singular has angles of exactly 0 or pi.  Shape (..., 3) -> (..., 3).
        """
        half = sides @ _HALF_SLACKS + _HALF_OFFSET         # s - jk, s - ik, s - ij, pi - s
        sin = np.sin(np.where(half < SNAP, 0.0, half))
        num = sin[..., [1, 0, 0]] * sin[..., [2, 2, 1]]
        return 2.0 * np.arctan2(np.sqrt(num), np.sqrt(sin[..., 3:] * sin[..., :3]))

    @staticmethod
    def corner_partials(sides: np.ndarray, angles: np.ndarray) -> np.ndarray:
        """``dA_q / d(side s)`` of triangles, shape (T, 3, 3), 0 at singular ones."""
        sin_side, sin_angle = np.sin(sides), np.sin(angles)
        opposite = sin_side[:, _OPPOSITE_SIDE]                       # (T, 3) per angle
        den = np.prod(sin_side, axis=-1)[:, None] / np.maximum(opposite, 1e-300) * sin_angle
        regular = (angles > 0.0) & (angles < np.pi) & (den > 0.0)
        rate = np.where(regular, opposite / np.where(regular, den, 1.0), 0.0)
        far = np.where(_FAR < 0, 0, _FAR)
        factor = np.where(_FAR < 0, 1.0, -np.cos(angles[:, far]))     # (T, 3, 3)
        return rate[:, :, None] * factor

    def _by_crease(self, values: np.ndarray) -> np.ndarray:
        """Sums of per-incidence values (..., K) over each crease's incidences: (..., m)."""
        if not len(self.creases):
            return np.zeros(values.shape[:-1] + (0,))
        return np.add.reduceat(values, self._starts, axis=-1)

    def fold_angles(self, beta: np.ndarray, signs: np.ndarray) -> np.ndarray:
        """Fold angles of the creases, rad in ``(-pi, pi]``.

        Parameters
        ----------
        beta : ndarray, shape (..., n - 3)
        signs : ndarray, shape (..., n - 2)

        Returns
        -------
        ndarray, shape (..., m)
        """
        angles = self.corner_angles(self._lengths(beta))[..., self._local, self._pos]
        return wrap(np.pi - self._by_crease(np.asarray(signs)[..., self._tri] * angles))

    def triangle_angles(self, beta: np.ndarray) -> np.ndarray:
        """Angle at its crease of each incidence (:meth:`incidences`), shape (..., K), rad."""
        return self.corner_angles(self._lengths(beta))[..., self._local, self._pos]

    def incidences(self):
        """Per incidence ``(row in creases, tree triangle)``: two int arrays of shape (K,)."""
        return self._row, self._tri

    def linearise(self, beta: np.ndarray, signs: np.ndarray):
        """Fold angles and their derivatives with respect to the diagonals.

        Parameters
        ----------
        beta : ndarray, shape (n - 3,)
        signs : ndarray, shape (n - 2,)

        Returns
        -------
        rho : ndarray, shape (m,)
            Fold angles, rad in ``(-pi, pi]``.
        jacobian : scipy.sparse.csr_matrix, shape (m, n - 3)
            ``d rho[creases[k]] / d beta[d]``, rad / rad.  At a singular triangle (its
            angles snapped to exactly 0 or pi) the derivatives of its angles are
            one-sided and infinite; they are returned as 0.
        """
        sides = self._lengths(beta)
        angles = self.corner_angles(sides)
        signs = np.asarray(signs, dtype=float)[self._tri]
        rho = wrap(np.pi - self._by_crease(signs * angles[self._local, self._pos]))
        partial = self.corner_partials(sides, angles)[self._local, self._pos]     # (K, 3)
        rows = np.broadcast_to(self._row[:, None], partial.shape)[self._diag]
        jac = scipy.sparse.csr_matrix(
            ((-signs[:, None] * partial)[self._diag], (rows, self._slot_cols[self._diag])),
            shape=(len(self.creases), self.dof))
        return rho, jac

    def curvature(self, beta: np.ndarray, signs: np.ndarray, weights: np.ndarray):
        """``sum_k weights[k] * Hessian of rho[creases[k]]`` in the diagonals.

        The Hessian of a triangle's angle in its three sides comes from one-sided
        differences of the exact partials, each probe keeping the triangle regular;
        triangles singular at ``beta`` (infinite curvature) contribute 0.  Shapes: ``beta``
        (n - 3,), ``signs`` (n - 2,), ``weights`` (m,); returns a scipy.sparse.csr_matrix
        of shape (n - 3, n - 3), 1 / rad.
        """
        sides = self._lengths(beta)
        partial = self.corner_partials(sides, self.corner_angles(sides))
        half = sides @ _HALF_SLACKS + _HALF_OFFSET
        second = np.zeros(partial.shape + (3,))                    # (T, q, s, s')
        for slot in range(3):
            room = [np.all(half + h * _HALF_SLACKS[slot] >= SNAP, axis=-1) & (half.min(-1)
                    >= SNAP) for h in (_PROBE, -_PROBE)]
            probe = np.where(room[0], _PROBE, np.where(room[1], -_PROBE, 0.0))
            moved = sides.copy()
            moved[:, slot] += probe
            change = self.corner_partials(moved, self.corner_angles(moved)) - partial
            second[..., slot] = change / np.where(probe == 0.0, 1.0, probe)[:, None, None]
        second = 0.5 * (second + np.swapaxes(second, -1, -2))
        weight = -np.asarray(weights, dtype=float)[self._row] * np.asarray(signs)[self._tri]
        block = weight[:, None, None] * second[self._local, self._pos]      # (K, 3, 3)
        both = self._diag[:, :, None] & self._diag[:, None, :]
        cols = np.broadcast_to(self._slot_cols[:, None, :], both.shape)
        return scipy.sparse.csr_matrix(
            (block[both], (np.swapaxes(cols, 1, 2)[both], cols[both])), shape=(self.dof,) * 2)
