"""Closed chains of links on the engine: planar loops with revolute joints and spatial loops
with spherical joints (the triangle trees of the paper's [14, 15], Theorem 1 with
triangles in R^2 and R^3).

Joint ``i`` is point ``P[i]``; link ``i`` joins ``P[i]`` and ``P[i + 1 mod n]`` and has
length ``lengths[i]`` (m).  A construction tree triangulates the loop; the shape
parameters are the lengths of its ``n - 3`` diagonals, and DStretch is the polytope of
their triangle inequalities (:mod:`fold_planner.simplex.stretch`).  Orientation data, free
of any loop constraint (DFlip): a sign per triangle in the plane (``2^(n-2)`` strata),
a dihedral angle per diagonal in space (a torus ``T^(n-3)``), see
:mod:`fold_planner.simplex.placement`.

Points are given in the loop's base frame: ``P[0]`` at the origin, link 0 along ``+x``, and
in space the first joint off that line in the ``x-y`` plane with ``y > 0``.
"""

from functools import cached_property
from typing import Optional, Tuple

import numpy as np

from fold_planner.errors import EmptyStretchError, FoldInputError, SuperSingularError
from fold_planner.inputs import as_batch, positive_values, sample_request, shown
from fold_planner.simplex import placement, sampling
from fold_planner.simplex.construction_tree import make_tree, TreeSpec
from fold_planner.simplex.kinds import PLANE, SPACE
from fold_planner.simplex.stretch import DStretch
from fold_planner.tolerances import REGULAR


class LoopDeformations:
    """Deformations of a loop: diagonals, orientation data and the points they place.

    Attributes
    ----------
    loop : Loop
    diagonals : ndarray, shape (..., n - 3)
        Diagonal lengths, m.
    orientation : ndarray
        Signs, shape (..., n - 2), int8 (0 at singular triangles), for a planar loop;
        dihedral angles, shape (..., n - 3), rad in ``(-pi, pi]`` (0 beside a singular
        triangle), for a spatial one.
    """

    def __init__(self, loop: 'Loop', diagonals: np.ndarray, orientation: np.ndarray,
                 points: Optional[np.ndarray] = None) -> None:
        self.loop = loop
        self.diagonals = diagonals
        self._orientation = orientation
        if points is not None:
            self.__dict__['points'] = points          # the cached_property's value

    @cached_property
    def singular(self) -> np.ndarray:
        """Which triangles are singular (collinear), shape (..., n - 2), bool."""
        return self.loop.stretch.singular(self.diagonals)

    @cached_property
    def orientation(self) -> np.ndarray:
        """Signs (0 exactly at singular triangles) or dihedral angles (see the class; 0 on a
        diagonal beside a singular triangle, where it turns nothing and reads 0)."""
        if self.loop.kind.orientation == 'dihedral':
            beside = self.singular[..., self.loop.tree.diagonal_triangles].any(axis=-1)
            return np.where(beside, 0.0, self._orientation)
        return np.where(self.singular, 0, self._orientation).astype(np.int8)

    @cached_property
    def points(self) -> np.ndarray:
        """Joint positions, shape (..., n, 2) or (..., n, 3), m: in the base frame, or as
        given (a path's points, in one continuous frame)."""
        loop = self.loop
        values = loop.stretch.lengths(self.diagonals)
        return base_frame(placement.place(loop.tree, loop.kind, values, self._orientation))

    @cached_property
    def super_singular(self) -> np.ndarray:
        """Which diagonals have length 0 (two joints coincide: the triangles on it turn
        freely about the joint), shape (..., n - 3), bool."""
        return self.diagonals <= REGULAR * self.loop.scale

    def __getitem__(self, index) -> 'LoopDeformations':
        return LoopDeformations(self.loop, self.diagonals[index], self._orientation[index])


class Loop:
    """A closed chain of ``n`` rigid links and its deformation space.

    Parameters
    ----------
    lengths : array_like, shape (n,)
        Link lengths, m, each ``> 0``; ``n >= 3``.
    tree : str or sequence of triples or ConstructionTree
        A triangulation of the loop: ``'fan:K'`` (default ``'fan:0'``, the diagonals from
        joint ``K``), ``'i,j,k;...'`` or a triangle list.
    limits : array_like, shape (n - 3, 2), optional
        ``[lo, hi]`` (m) per diagonal, e.g. the stroke of a prismatic actuator between two
        joints; ``hi`` may be ``inf``.

    Raises
    ------
    FoldInputError
        Bad lengths, tree or limits.
    EmptyStretchError
        The loop cannot close (a link longer than all the others together), or
        the limits leave no room.
    """

    kind = PLANE

    def __init__(self, lengths, tree: TreeSpec = 'fan:0', limits=None) -> None:
        self.lengths = positive_values(lengths, 'lengths')
        self.n = len(self.lengths)
        self.tree = make_tree(tree, self.n)
        self.stretch = DStretch(self.lengths, self.tree, self.kind, _limits(limits, self.n))
        #: m: the longest link; tolerances of lengths are relative to it
        self.scale = float(self.lengths.max())
        if self.stretch.is_empty:
            raise EmptyStretchError(
                f'lengths {shown(self.lengths)} m: DStretch is empty, the loop cannot close'
                + (' within the limits' if limits is not None else
                   ' (a link is longer than all the others together)'))

    dimension = property(lambda self: self.n - 3, doc='Number of diagonals, ``n - 3``.')

    @property
    def ranges(self) -> np.ndarray:
        """Exact range of every diagonal over DStretch, shape (n - 3, 2), m."""
        return self.stretch.ranges

    def sample(self, count: int = 1, method: str = 'fast', rng=None) -> LoopDeformations:
        """Draw ``count`` deformations (:mod:`fold_planner.simplex.sampling` methods) with
        random orientation data; ``rng`` a Generator or a seed."""
        rng = sample_request(count, method, sampling.METHODS, self.n, rng)
        diagonals = sampling.sample(self.stretch, int(count), method, rng)
        orientation = sampling.random_orientation(self.kind, self.n, int(count), rng)
        return LoopDeformations(self, diagonals, orientation)

    def forward(self, diagonals, orientation) -> LoopDeformations:
        """Forward kinematics of one deformation or a batch.

        Parameters
        ----------
        diagonals : array_like, shape (..., n - 3)
            Diagonal lengths, m, in DStretch (to 1e-9 of the longest link).
        orientation : array_like
            Signs in {-1, 0, 1}, shape (..., n - 2) (0 only at singular triangles), or
            for a spatial loop dihedral angles, shape (..., n - 3), rad.

        Raises
        ------
        SuperSingularError
            A diagonal of length 0: the deformation is not determined there; in space also
            collinear triangles between two non-collinear ones (their turn is lost).
        """
        x = as_batch(np.empty(np.shape(orientation)[:-1] + (0,)) if self.n == 3 else diagonals,
                     self.n - 3, 'diagonals')
        orient = self._orientation(orientation, x.shape[:-1])
        far = np.argwhere(~self.stretch.contains(x).reshape(-1))
        if far.size:
            row = x[np.unravel_index(far[0, 0], x.shape[:-1])]
            t = int(np.argmin(self.stretch.slacks(row).min(axis=-1)))
            raise FoldInputError(f'diagonals are outside DStretch: triangle {t} '
                                 f'{self.tree.triangles[t].tolist()} cannot be formed (or a '
                                 'diagonal is outside its limits)')
        result = LoopDeformations(self, x, orient)
        if np.any(result.super_singular):
            d = int(np.argwhere(result.super_singular)[0][-1])
            raise SuperSingularError(f'diagonals[{d}] {self.tree.diagonals[d].tolist()} has '
                                     'length 0: the triangles on it turn freely about the '
                                     'joint, so the deformation is not determined')
        if self.kind.orientation == 'dihedral' and np.any(_unhinged(self.tree, result.singular)):
            raise SuperSingularError('diagonals: a chain of collinear triangles lies between two '
                                     'non-collinear ones; their turn about its line is no '
                                     'dihedral of this tree, so the deformation is not '
                                     'determined')
        if self.kind.orientation == 'sign' and np.any((orient == 0) & ~result.singular):
            t = int(np.argwhere((orient == 0) & ~result.singular)[0][-1])
            raise FoldInputError(f'signs[{t}] = 0 but triangle {t} is not singular: give +-1')
        return result

    def _orientation(self, values, batch: Tuple[int, ...]) -> np.ndarray:
        name, width = (('dihedrals', self.n - 3) if self.kind.orientation == 'dihedral'
                       else ('signs', self.n - 2))
        arr = as_batch(values, width, name) if width else np.empty(batch + (0,))
        if arr.shape[:-1] != batch:
            raise FoldInputError(f'{name}: batch shape {arr.shape[:-1]} does not match '
                                 f'diagonals {batch}')
        if name == 'signs':
            if not np.all(np.isin(arr, (-1, 0, 1))):
                raise FoldInputError('signs: every sign must be -1, 0 or +1')
            return arr.astype(np.int8)
        return np.angle(np.exp(1j * arr))            # wrapped into (-pi, pi]

    def inverse(self, points, atol: float = 1e-6) -> Tuple[np.ndarray, np.ndarray]:
        """Diagonals (m) and orientation data from joint positions, shape (..., n, dim), any
        rigid placement; ``atol`` (m) is how far the links may miss their lengths."""
        arr = as_batch(points, self.kind.dim, 'points')
        if arr.ndim < 2 or arr.shape[-2] != self.n:
            raise FoldInputError(f'points: expected shape (..., {self.n}, {self.kind.dim}), '
                                 f'got {arr.shape}')
        values = placement.measure(self.tree, self.kind, arr)
        miss = np.abs(values[..., :self.n] - self.lengths)
        if np.any(miss > atol):
            i = int(np.argwhere(miss > atol)[0][-1])
            raise FoldInputError(f'points: link {i} is {np.max(miss[..., i]):.3g} m off its '
                                 'length')
        return values[..., self.n:], placement.orientations(self.tree, self.kind, arr)


class PlanarLoop(Loop):
    """A planar loop with revolute joints (triangles in R^2, a sign each)."""

    kind = PLANE


class SpatialLoop(Loop):
    """A spatial loop with spherical joints (triangles in R^3, a dihedral angle per
    diagonal)."""

    kind = SPACE


def _unhinged(tree, singular: np.ndarray) -> np.ndarray:
    """Which spatial deformations (shape (...)) have a cluster of singular triangles, joined
    by diagonals, beside two or more regular triangles (``singular`` shape (..., n - 2)).

    The cluster's points lie on one line, and the turn of the regular triangles beside it
    about that line is no dihedral of the tree (every dihedral reads 0 at a singular
    triangle; placement hinges on a fixed perpendicular there).
    """
    flat = singular.reshape(-1, singular.shape[-1])
    m = flat.shape[-1]
    t1, t2 = tree.diagonal_triangles.T
    rows = np.arange(len(flat))[:, None]
    label = np.where(flat, np.arange(m), m)          # a cluster's label: its least triangle
    inner = flat[:, t1] & flat[:, t2]
    while True:
        low = np.where(inner, np.minimum(label[:, t1], label[:, t2]), m)
        new = label.copy()
        np.minimum.at(new, (rows, t1), low)
        np.minimum.at(new, (rows, t2), low)
        if np.array_equal(new, label):
            break
        label = new
    beside = flat[:, t1] != flat[:, t2]              # a cluster's diagonal to a regular triangle
    cluster = np.where(flat[:, t1], label[:, t1], label[:, t2])
    count = np.zeros((len(flat), m + 1), dtype=int)
    np.add.at(count, (np.broadcast_to(rows, beside.shape)[beside], cluster[beside]), 1)
    return np.any(count[:, :m] >= 2, axis=-1).reshape(singular.shape[:-1])


def _limits(limits, n: int) -> Optional[np.ndarray]:
    if limits is None:
        return None
    try:
        arr = np.asarray(limits, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'limits: {limits!r} is not numeric') from None
    if arr.shape != (n - 3, 2) or np.any(np.isnan(arr)) or np.any(arr[:, 0] > arr[:, 1]) \
            or np.any(arr[:, 0] < 0) or np.any(np.isinf(arr[:, 0])):
        raise FoldInputError(f'limits: need {n - 3} pairs [lo, hi] with 0 <= lo <= hi '
                             '(m, hi may be inf)')
    return arr


def base_frame(points: np.ndarray) -> np.ndarray:
    """Points moved rigidly so that ``P[0]`` is the origin and ``P[1]`` on ``+x``; in space,
    the first point off that line in the ``x-y`` plane with ``y > 0``.  Shape kept."""
    p = points - points[..., :1, :]
    x = p[..., 1, :] / np.linalg.norm(p[..., 1, :], axis=-1, keepdims=True)
    if p.shape[-1] == 2:
        rot = np.stack([x, np.stack([-x[..., 1], x[..., 0]], axis=-1)], axis=-1)
        return p @ rot
    off = p - np.sum(p * x[..., None, :], axis=-1, keepdims=True) * x[..., None, :]
    norm = np.linalg.norm(off, axis=-1)
    first = np.argmax(norm > REGULAR * np.max(norm, axis=-1, keepdims=True), axis=-1)
    y = np.take_along_axis(off, first[..., None, None], axis=-2)[..., 0, :]
    y_norm = np.linalg.norm(y, axis=-1, keepdims=True)
    fallback = np.cross(x, np.where(np.abs(x[..., :1]) < 0.9, [1.0, 0, 0], [0, 1.0, 0]))
    y = np.where(y_norm > 0, y / np.where(y_norm > 0, y_norm, 1.0), fallback)
    y = y / np.linalg.norm(y, axis=-1, keepdims=True)
    rot = np.stack([x, y, np.cross(x, y)], axis=-1)
    return p @ rot
