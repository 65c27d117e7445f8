"""Approach One of the paper (Section IV.A): a single-vertex fold by a tree of tetrahedra.

Point ``P[i]`` lies on crease ``i`` at distance ``r[i]`` from the apex ``O``.  Each
triangle ``(i, j, k)`` of the fold's construction tree gives the tetrahedron
``(O, P[i], P[j], P[k])``; the shape parameters are the squared lengths ``D`` of the tree's
diagonals (m^2) and the orientation signs are ``sign(det[P[i], P[j], P[k]])``, the same
signs as Approach Two's.  DStretch is the spectrahedron where every tetrahedron's Gram
matrix is positive semidefinite (:class:`fold_planner.simplex.kinds.ConeTetrahedra`), and
placement is trilateration in R^3 (:mod:`fold_planner.simplex.placement`), independent of
the spherical placement.

A diagonal ``(i, k)`` has ``D = r_i^2 + r_k^2 - 2 r_i r_k cos beta``, with ``beta`` its
central angle (Approach Two's parameter): the two approaches describe the same
deformations coordinate by coordinate (DESIGN.md section 3).
"""

from typing import Tuple

import numpy as np

from fold_planner.errors import FoldInputError, SuperSingularError
from fold_planner.inputs import as_batch, as_directions, positive_values, sample_request
from fold_planner.simplex import kinematics, placement, sampling
from fold_planner.simplex.kinds import ConeTetrahedra
from fold_planner.simplex.stretch import DStretch
from fold_planner.systems.vertex_fold import Deformations, SingleVertexFold
from fold_planner.tolerances import RANGE_END


#: Samplers of a spectrahedron (the ``lp`` baseline needs a polytope).
METHODS = ('fast', 'uniform')


class TetrahedralDeformations(Deformations):
    """Deformations of Approach One: the fold's :class:`Deformations` (diagonals as central
    angles, rad), placed by tetrahedra.

    Attributes
    ----------
    squared_diagonals : ndarray, shape (..., n - 3)
        ``D`` of the tree's diagonals, m^2.
    points : ndarray, shape (..., n, 3)
        ``P[i]`` at distance ``r[i]`` on crease ``i``, in the base panel frame, m.
    """

    def __init__(self, approach: 'TetrahedralVertexFold', squared: np.ndarray,
                 signs: np.ndarray, points: np.ndarray) -> None:
        radii = approach.radii[:, None]
        directions = kinematics.to_base_frame(points / radii)
        super().__init__(approach.fold, approach.angles(squared), signs, directions)
        self.approach = approach
        self.squared_diagonals = squared
        self.points = directions * radii

    @property
    def super_singular(self) -> np.ndarray:
        """Which diagonals are at an end of their range, shape (..., n - 3), bool
        (:meth:`TetrahedralVertexFold.super_singular`)."""
        return self.approach.super_singular(self.squared_diagonals)

    def __getitem__(self, index) -> 'TetrahedralDeformations':
        return TetrahedralDeformations(self.approach, self.squared_diagonals[index],
                                       self._signs[index], self.points[index])


class TetrahedralVertexFold:
    """A single-vertex fold described by tetrahedra (Approach One).

    Parameters
    ----------
    fold : SingleVertexFold
        The fold (its sector angles and construction tree).
    radii : array_like, shape (n,), optional
        Distances ``r[i]`` of the points from the apex, m; all 1 m by default.
    """

    def __init__(self, fold: SingleVertexFold, radii=None) -> None:
        self.fold = fold
        n = fold.n
        self.radii = np.ones(n) if radii is None else positive_values(radii, 'radii', n)
        self.kind = ConeTetrahedra(self.radii, fold.tree)
        self.stretch = DStretch(self.kind.squared(np.arange(n), fold.sector_angles),
                                fold.tree, self.kind)

    def squared(self, beta: np.ndarray) -> np.ndarray:
        """Squared diagonal lengths (m^2) of central angles ``beta`` (..., n - 3), rad."""
        return self.kind.squared(self.fold.n + np.arange(self.fold.n - 3), beta)

    def angles(self, squared: np.ndarray) -> np.ndarray:
        """Central angles (rad) of squared diagonal lengths ``squared`` (..., n - 3), m^2."""
        return self.kind.angle(self.fold.n + np.arange(self.fold.n - 3), squared)

    def sample(self, count: int = 1, method: str = 'fast', rng=None,
               signs=None) -> TetrahedralDeformations:
        """Draw ``count`` deformations in squared lengths, with random signs or the sign
        vector ``signs`` for all (as :meth:`SingleVertexFold.sample`).

        ``method`` is one of ``METHODS``.  ``'fast'`` maps the fold's fast spherical draws
        to squared lengths edge by edge (exact: the map is one-to-one between the two
        DStretches, and compiled for large folds); ``'uniform'`` is the Gibbs sampler of the
        uniform law in ``D`` (not in ``beta``).
        """
        rng = sample_request(count, method, METHODS, self.fold.n, rng)
        sign_batch = self.fold.sample_signs(int(count), rng, signs)
        if method == 'fast':
            squared = self.squared(sampling.sample(self.fold.stretch, int(count), method, rng))
        else:
            squared = sampling.sample(self.stretch, int(count), method, rng)
        return self._placed(squared, sign_batch)

    def _placed(self, squared: np.ndarray, signs: np.ndarray) -> TetrahedralDeformations:
        values = self.stretch.lengths(squared)
        points = placement.place(self.fold.tree, self.kind, values, signs)
        return TetrahedralDeformations(self, squared, signs, points)

    def forward(self, squared_diagonals, signs) -> TetrahedralDeformations:
        """Forward kinematics from squared diagonal lengths (..., n - 3), m^2, in DStretch,
        and signs (..., n - 2) (0 only at singular tetrahedra).

        Raises
        ------
        SuperSingularError
            A diagonal at an end of its range (:meth:`super_singular`; creases coinciding
            or opposite): the tetrahedra on it do not fix the deformation.
        """
        sign_arr = self.fold.validate_signs(signs)
        squared = as_batch(np.empty(sign_arr.shape[:-1] + (0,)) if self.fold.n == 3
                           else squared_diagonals, self.fold.n - 3, 'squared_diagonals')
        if squared.shape[:-1] != sign_arr.shape[:-1]:
            raise FoldInputError(f'signs: batch shape {sign_arr.shape[:-1]} does not match '
                                 f'squared_diagonals {squared.shape[:-1]}')
        outside = ~self.stretch.contains(squared)
        if np.any(outside):
            raise FoldInputError('squared_diagonals are outside DStretch: a tetrahedron has a '
                                 'Gram matrix that is not positive semidefinite (it cannot be '
                                 'formed)')
        near = self.super_singular(squared)
        if np.any(near):
            d = int(np.argwhere(near)[0][-1])
            raise SuperSingularError(f'squared_diagonals[{d}] is at (r_i - r_k)^2 or '
                                     f'(r_i + r_k)^2 (to {RANGE_END:g} of their gap): creases '
                                     f'{self.fold.tree.diagonals[d].tolist()} coincide or are '
                                     'opposite, and the deformation is not determined there')
        zero = sign_arr == 0
        loose = zero & ~self.stretch.singular(squared) if zero.any() else zero
        if np.any(loose):
            t = int(np.argwhere(loose)[0][-1])
            raise FoldInputError(f'signs[{t}] = 0 but tetrahedron {t} is not flat: give +-1')
        return self._placed(squared, sign_arr)

    def super_singular(self, squared: np.ndarray) -> np.ndarray:
        """Which diagonals (squared lengths (..., n - 3), m^2) are at ``(r_i - r_k)^2`` or
        ``(r_i + r_k)^2`` within ``RANGE_END`` of that gap; bool, same shape.

        Tested in ``D``, not in ``beta``: ``D - (r_i - r_k)^2 ~ r_i r_k beta^2``, so a share
        ``RANGE_END`` of the gap ``4 r_i r_k`` is ``beta ~ 2e-6`` rad, while rounding of ``D``
        (1e-16 of it) is ``beta ~ 1e-8`` rad.
        """
        lo, hi = self.kind.bounds(self.fold.n + np.arange(self.fold.n - 3))
        return np.minimum(squared - lo, hi - squared) <= RANGE_END * (hi - lo)

    def inverse(self, points, atol: float = 1e-6) -> Tuple[np.ndarray, np.ndarray]:
        """Squared diagonal lengths (m^2) and signs from points ``P`` (..., n, 3), m, the
        apex at the origin; ``atol`` (m^2) is how far the links may miss."""
        arr = np.asarray(as_batch(points, 3, 'points'))
        if arr.ndim < 2 or arr.shape[-2] != self.fold.n:
            raise FoldInputError(f'points: expected shape (..., {self.fold.n}, 3)')
        as_directions(arr, self.fold.n)                      # finite and non-zero
        radius_miss = np.abs(np.linalg.norm(arr, axis=-1) - self.radii)
        values = placement.measure(self.fold.tree, self.kind, arr)
        miss = np.abs(values[..., :self.fold.n] - self.stretch.sides)
        if np.any(radius_miss > atol) or np.any(miss > atol):
            raise FoldInputError('points: not at the radii from the apex, or links off their '
                                 f'squared lengths by more than {atol:g}')
        signs = placement.orientations(self.fold.tree, self.kind, arr)
        squared = values[..., self.fold.n:]
        return squared, np.where(self.stretch.singular(squared), 0, signs).astype(np.int8)
