"""SingleVertexFold: the user-facing model of a single-vertex rigid fold."""

from functools import cached_property
from typing import Optional, Sequence, Tuple

import numpy as np

from fold_planner.errors import EmptyStretchError, FoldInputError, SuperSingularError
from fold_planner.geometry.spherical import unit
from fold_planner.inputs import (as_batch, as_directions, sample_request, shown,
                                 validate_sector_angles)
from fold_planner.simplex import kinematics, sampling
from fold_planner.simplex.construction_tree import make_tree, TreeSpec
from fold_planner.simplex.stretch import DStretch
from fold_planner.systems.assignment import validate_assignment
from fold_planner.tolerances import ROUNDING, TOLERANCE

#: Digits up to which ``strata_text`` writes the strata count out.
STRATA_DIGITS = 30


def at_zero_or_pi(beta: np.ndarray) -> np.ndarray:
    """Which diagonals (..., n - 3), rad, are within TOLERANCE of 0 or pi; bool, same shape."""
    return (beta <= TOLERANCE) | (beta >= np.pi - TOLERANCE)


class Deformations:
    """Deformations of a fold: shape parameters, signs and what follows from them.

    Arrays carry a leading batch shape ``...`` (``(count,)`` for samples, ``()``
    for a single deformation).  Crease directions, fold angles and singular
    triangles are computed on first access.

    Attributes
    ----------
    fold : SingleVertexFold
    diagonals : ndarray, shape (..., n - 3)
        Shape parameters ``beta``, rad.

    Notes
    -----
    A deformation made from crease directions (:meth:`SingleVertexFold.configuration`,
    the flat state, fully folded states) carries them, and its fold angles, as given: exact
    where the tree's placement is not determined (a diagonal at 0 or pi) and where a fold
    angle of exactly +-pi says which side a crease folded from.  Batches are computed in
    chunks (:func:`fold_planner.simplex.sampling.in_chunks`).
    """

    def __init__(self, fold: 'SingleVertexFold', diagonals: np.ndarray, signs: np.ndarray,
                 crease_directions: Optional[np.ndarray] = None,
                 fold_angles: Optional[np.ndarray] = None) -> None:
        self.fold = fold
        self.diagonals = diagonals
        self._signs = signs
        for name, value in (('crease_directions', crease_directions),
                            ('fold_angles', fold_angles)):
            if value is not None:
                self.__dict__[name] = value      # the cached_property's value

    def _chunked(self, compute, *arrays: np.ndarray) -> np.ndarray:
        """``compute(*arrays)`` over chunks of the batch (:func:`sampling.in_chunks`)."""
        return sampling.in_chunks(compute, self.fold.n, self.diagonals.ndim > 1, *arrays)

    @cached_property
    def singular(self) -> np.ndarray:
        """Which triangles are singular, shape (..., n - 2), bool."""
        return self._chunked(self.fold.stretch.singular, self.diagonals)

    @property
    def singular_triangles(self) -> list:
        """Indices of singular triangles (one deformation) or a list of them (a batch)."""
        if self.singular.ndim == 1:
            return np.flatnonzero(self.singular).tolist()
        return [np.flatnonzero(row).tolist() for row in self.singular]

    @cached_property
    def signs(self) -> np.ndarray:
        """Orientation signs, shape (..., n - 2), int8; 0 exactly at singular triangles."""
        return np.where(self.singular, 0, self._signs).astype(np.int8)

    @cached_property
    def crease_directions(self) -> np.ndarray:
        """Unit crease directions in the base panel frame, shape (..., n, 3)."""
        fold = self.fold

        def place(beta, signs):
            return kinematics.crease_directions(fold.tree, fold.stretch.lengths(beta), signs)
        return self._chunked(place, self.diagonals, self._signs)

    @cached_property
    def fold_angles(self) -> np.ndarray:
        """Fold angle of every crease, shape (..., n), rad in ``(-pi, pi]``."""
        return self._chunked(kinematics.fold_angles, self.crease_directions)

    @cached_property
    def panel_frames(self) -> np.ndarray:
        """Panel rotations in the base panel frame, shape (..., n, 3, 3)."""
        return self._chunked(kinematics.panel_frames, self.crease_directions)

    @cached_property
    def super_singular(self) -> np.ndarray:
        """Which diagonals are at 0 or pi (within TOLERANCE), shape (..., n - 3), bool."""
        return at_zero_or_pi(self.diagonals)

    def __getitem__(self, index) -> 'Deformations':
        given = {name: self.__dict__[name][index] for name in ('crease_directions', 'fold_angles')
                 if name in self.__dict__}
        return Deformations(self.fold, self.diagonals[index], self._signs[index], **given)


class SingleVertexFold:
    """A single-vertex rigid fold and its deformation space.

    Parameters
    ----------
    sector_angles : array_like, shape (n,)
        Panel angles at the apex, rad, each in ``(0, pi)``; panel ``i`` lies
        between creases ``i`` and ``i + 1``.  Angles summing to ``2 pi`` within
        ``n * ROUNDING`` (1e-6 rad per angle, rounded input) are scaled to sum to exactly
        ``2 pi``; ``closure_snap`` says by how much they missed.  Likewise an alternating
        sum within ``n * ROUNDING`` of 0 (Kawasaki) is made exactly 0 by scaling the even
        and the odd sectors (``kawasaki_snap``), so that flat-folded states close exactly.
    tree : str or sequence of triples or ConstructionTree
        ``'fan:K'`` (default ``'fan:0'``), ``'i,j,k;...'`` or a triangle list.
    assignment : str or sequence of str, optional
        One of ``M`` (mountain, fold angle <= 0), ``V`` (valley, >= 0), ``F`` (stays
        flat) or ``U`` (free) per crease; all ``U`` by default.

    Raises
    ------
    FoldInputError
        Bad sector angles, tree or assignment.
    EmptyStretchError
        The spherical polygon cannot close: the fold has no deformation at all.
    """

    def __init__(self, sector_angles, tree: TreeSpec = 'fan:0', assignment=None) -> None:
        alpha = validate_sector_angles(sector_angles)
        self.closure_snap = float(alpha.sum() - 2 * np.pi)
        if abs(self.closure_snap) <= ROUNDING * len(alpha):
            alpha = alpha * (2 * np.pi / alpha.sum())
        else:
            self.closure_snap = 0.0
        alternating = alpha[0::2].sum() - alpha[1::2].sum()
        self.kawasaki_snap = 0.0
        if self.closure_snap or abs(alpha.sum() - 2 * np.pi) <= TOLERANCE:
            if len(alpha) % 2 == 0 and 0 < abs(alternating) <= ROUNDING * len(alpha):
                self.kawasaki_snap = float(alternating)
                alpha = alpha.copy()
                alpha[0::2] *= np.pi / alpha[0::2].sum()
                alpha[1::2] *= np.pi / alpha[1::2].sum()
        self.sector_angles = alpha
        self.n = len(alpha)
        self.assignment = validate_assignment(assignment, self.n)
        self.tree = make_tree(tree, self.n)
        self.stretch = DStretch(self.sector_angles, self.tree)
        if self.stretch.is_empty:
            raise EmptyStretchError(
                f'sector_angles {shown(np.degrees(self.sector_angles))} deg: DStretch is empty, '
                'the fold has no deformation at all (the spherical polygon cannot close)')
        self._charts = {self.tree.spec: self}

    def with_tree(self, tree: TreeSpec) -> 'SingleVertexFold':
        """The same fold (sector angles, assignment) over another construction tree (cached)."""
        new = make_tree(tree, self.n)
        same = np.array_equal(*(np.unique(t.triangles, axis=0) for t in (new, self.tree)))
        spec = self.tree.spec if same else new.spec
        if spec not in self._charts:
            chart = SingleVertexFold(self.sector_angles, spec, self.assignment)
            chart._charts = self._charts
            self._charts[spec] = chart
        return self._charts[spec]

    dof = property(lambda self: self.n - 3, doc='Degrees of freedom of DSpace, ``n - 3``.')

    @property
    def strata(self) -> int:
        """Number of strata (one per sign vector), ``2 ** (n - 2)``: see ``strata_text``."""
        return 2 ** (self.n - 2)

    @property
    def strata_text(self) -> str:
        """The strata count to print: its digits, or ``'2^1998'`` past ``STRATA_DIGITS``."""
        digits = int((self.n - 2) * np.log10(2)) + 1
        return str(self.strata) if digits <= STRATA_DIGITS else f'2^{self.n - 2}'

    @property
    def developable(self) -> bool:
        """Whether the sector angles sum to ``2 pi`` (input within 1e-6 rad snapped)."""
        return bool(abs(self.sector_angles.sum() - 2 * np.pi) <= TOLERANCE)

    @property
    def flat_foldable(self) -> bool:
        """Kawasaki: developable, even n, alternating sum 0 (to 1e-6 rad per angle)."""
        alternating = self.sector_angles[0::2].sum() - self.sector_angles[1::2].sum()
        return bool(self.developable and self.n % 2 == 0
                    and abs(alternating) <= ROUNDING * self.n)

    def validate_signs(self, signs) -> np.ndarray:
        """Signs as an int8 array of shape (..., n - 2) with values in {-1, 0, +1}."""
        arr = as_batch(signs, self.n - 2, 'signs')
        bad = np.argwhere(~np.isin(arr, (-1, 0, 1)))
        if bad.size:
            raise FoldInputError(f'signs: every sign must be -1, 0 or +1, got '
                                 f'{float(arr[tuple(bad[0])]):g} at {tuple(bad[0].tolist())}')
        return arr.astype(np.int8)

    def sample(self, count: int = 1, method: str = 'fast', rng=None,
               signs: Optional[Sequence[int]] = None) -> Deformations:
        """Draw ``count`` deformations.

        Parameters
        ----------
        count : int
            Number of deformations, ``1 .. budget.MAX_SAMPLES``, with ``count * n`` at most
            ``budget.MAX_SAMPLE_WORK`` (``budget.MAX_LP_SAMPLE_WORK`` for ``'lp'``).
        method : {'fast', 'uniform', 'lp'}
            Sampler of the shape parameters, see :mod:`fold_planner.simplex.sampling`.
        rng : numpy.random.Generator or int, optional
            Source of randomness, or a seed (a fresh unseeded one by default).
        signs : sequence of int, shape (n - 2,), optional
            Signs (+1 / -1) for every sample; random when omitted.

        Returns
        -------
        Deformations
            ``.diagonals`` of shape (count, n - 3), ``.signs`` (count, n - 2).  ``fast``
            and ``uniform`` samples are interior unless DStretch has no interior.
        """
        rng = sample_request(count, method, sampling.METHODS, self.n, rng)
        sign_batch = self.sample_signs(int(count), rng, signs)
        beta = sampling.sample(self.stretch, int(count), method, rng)
        return Deformations(self, beta, sign_batch)

    def sample_signs(self, count: int, rng: np.random.Generator, signs=None) -> np.ndarray:
        """Signs of ``count`` samples, shape (count, n - 2), int8: random +-1, or the one
        sign vector ``signs`` (+-1 each) for all."""
        if signs is None:
            return sampling.random_signs(rng, (count, self.n - 2))
        fixed = self.validate_signs(signs)
        if fixed.ndim != 1:
            raise FoldInputError(f'signs: give one sign vector of {self.n - 2} values for '
                                 f'all samples, got shape {fixed.shape}')
        if np.any(fixed == 0):
            raise FoldInputError('signs: give one +1 / -1 per triangle; sampled deformations '
                                 'are not singular, so 0 is not a possible sign')
        return np.broadcast_to(fixed, (count, self.n - 2))

    def forward(self, diagonals, signs) -> Deformations:
        """Forward kinematics of one deformation or a batch.

        Parameters
        ----------
        diagonals : array_like, shape (..., n - 3)
            Shape parameters, rad; must lie in DStretch (to 1e-9 rad).
        signs : array_like, shape (..., n - 2)
            Orientation signs; 0 is accepted only for triangles that are
            singular at ``diagonals``.

        Returns
        -------
        Deformations
            With ``crease_directions`` (..., n, 3), ``fold_angles`` (..., n)
            and ``singular_triangles``.

        Raises
        ------
        SuperSingularError
            A diagonal is at 0 or pi: this tree does not determine the deformation there
            (see :meth:`configuration` for deformations given by crease directions).
        """
        sign_arr = self.validate_signs(signs)
        if self.n == 3 and np.size(diagonals) == 0:     # no diagonals: one per sign vector
            diagonals = np.empty(sign_arr.shape[:-1] + (0,))
        beta = as_batch(diagonals, self.n - 3, 'diagonals')
        if beta.shape[:-1] != sign_arr.shape[:-1]:
            raise FoldInputError(f'signs: batch shape {sign_arr.shape[:-1]} does not match '
                                 f'diagonals {beta.shape[:-1]}')
        self._check_inside(beta)
        self._check_determined(beta)
        result = Deformations(self, beta, sign_arr)
        loose = (sign_arr == 0) & ~result.singular
        if np.any(loose):
            t = int(np.argwhere(loose)[0][-1])
            raise FoldInputError(f'signs[{t}] = 0 but triangle {t} '
                                 f'{self.tree.triangles[t].tolist()} is not singular at these '
                                 'diagonals: give +1 or -1')
        return result

    def _check_determined(self, beta: np.ndarray) -> None:
        """Raise SuperSingularError where a diagonal is at 0 or pi (within TOLERANCE)."""
        near = at_zero_or_pi(beta)
        if not np.any(near):
            return
        at = np.argwhere(near)[0]
        d, value = int(at[-1]), float(beta[tuple(at)])
        i, k = self.tree.diagonals[d].tolist()
        end = 'coincide' if value < 1.0 else 'are opposite'
        raise SuperSingularError(
            f'diagonals[{d}] ({i},{k}) = {np.degrees(value):.6g} deg is super-singular: creases '
            f'{i} and {k} {end}, so the two halves of the vertex turn freely about them and '
            f'(diagonals, signs) of tree {self.tree.label} do not determine the deformation; '
            'give it in another tree, or as crease directions or fold angles')

    def _check_inside(self, beta: np.ndarray) -> None:
        far = np.argwhere((beta < -TOLERANCE) | (beta > np.pi + TOLERANCE))
        if far.size:
            raise FoldInputError(f'diagonals[{far[0][-1]}] = {beta[tuple(far[0])]:.6g} rad is '
                                 'outside [0, pi]')
        outside = np.argwhere(~self.stretch.contains(beta).reshape(-1))
        if not outside.size:
            return
        row = beta.reshape(-1, beta.shape[-1])[outside[0, 0]]
        slack = self.stretch.slacks(row)
        t = int(np.argmin(slack.min(axis=-1)))
        own = self.tree.triangle_edges[t] - self.n
        where = 'a diagonal is outside [0, pi]' if slack.min() >= -TOLERANCE else (
            f'triangle {t} {self.tree.triangles[t].tolist()} (diagonals '
            f'[{shown(np.degrees(row[own[own >= 0]]))}] deg) misses a spherical '
            f'triangle inequality by {-slack[t].min():.3g} rad')
        raise FoldInputError(f'diagonals are outside DStretch: {where}')

    def inverse(self, crease_directions, atol: float = 1e-6) -> Tuple[np.ndarray, np.ndarray]:
        """Shape parameters and signs from crease directions.

        Parameters
        ----------
        crease_directions : array_like, shape (..., n, 3)
            Crease direction vectors (normalised here), any rigid placement.
        atol : float
            How far, in rad, the poses may miss the sector angles.

        Returns
        -------
        diagonals : ndarray, shape (..., n - 3)
        signs : ndarray of int8, shape (..., n - 2)
            0 where the triangle is singular.
        """
        if not (np.isfinite(atol) and atol >= 0):
            raise FoldInputError(f'atol: {atol!r} must be a finite angle >= 0, rad')
        points = as_directions(crease_directions, self.n)
        lengths = kinematics.edge_lengths(self.tree, points)
        miss = np.abs(lengths[..., :self.n] - self.sector_angles)
        if np.any(miss > atol):
            i = int(np.argwhere(miss > atol)[0][-1])
            raise FoldInputError(f'crease_directions: creases {i} and {(i + 1) % self.n} are '
                                 f'{np.max(miss[..., i]):.3g} rad off sector angle {i}')
        beta = lengths[..., self.n:]
        signs = np.sign(kinematics.triangle_determinants(self.tree, points)).astype(np.int8)
        return beta, np.where(self.stretch.singular(beta), 0, signs).astype(np.int8)

    def configuration(self, crease_directions, fold_angles=None) -> Deformations:
        """The deformation with given crease directions, exact even where this tree is not.

        Parameters
        ----------
        crease_directions : array_like, shape (..., n, 3)
            Any rigid placement; normalised and expressed in the base panel's frame.
        fold_angles : array_like, shape (..., n), optional
            Fold angles, rad, when the directions leave their sign open: a crease at
            exactly +-pi (stacked panels) is +pi or -pi only by the side it folded from.

        Returns
        -------
        Deformations
            Diagonals and signs of this tree (0 at singular triangles), with the given
            directions and fold angles.
        """
        beta, signs = self.inverse(crease_directions)
        points = kinematics.to_base_frame(unit(np.asarray(crease_directions, dtype=float)))
        angles = kinematics.fold_angles(points) if fold_angles is None \
            else np.asarray(fold_angles, dtype=float)
        return Deformations(self, beta, signs, points, angles)

    def flat(self) -> Deformations:
        """The unfolded state of a developable fold: every crease in the base panel's plane.

        Raises
        ------
        FoldInputError
            The sector angles do not sum to ``2 pi`` (within 1e-6 rad).
        """
        if not self.developable:
            total = np.degrees(self.sector_angles.sum())
            raise FoldInputError(f'goal: flat needs a developable fold (sector angles summing to '
                                 f'360 deg within {ROUNDING:g} rad per angle), these sum to '
                                 f'{total:.9g} deg')
        phi = np.concatenate([[0.0], np.cumsum(self.sector_angles[:-1])])
        points = np.stack([np.cos(phi), np.sin(phi), np.zeros(self.n)], axis=-1)
        return self.configuration(points, np.zeros(self.n))
