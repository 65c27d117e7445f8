"""SingleVertexFold: the user-facing model of a single-vertex rigid fold."""

from functools import cached_property
from typing import Optional, Sequence, Tuple

import numpy as np

from fold_planner import kinematics, sampling
from fold_planner.construction_tree import make_tree, TreeSpec
from fold_planner.errors import EmptyStretchError, FoldInputError
from fold_planner.stretch import DStretch, TOLERANCE

#: Largest count one ``sample`` call accepts.
MAX_SAMPLES = 1_000_000


def validate_sector_angles(sector_angles) -> np.ndarray:
    """Check sector angles (rad) and return them as a float array of shape (n,).

    Raises
    ------
    FoldInputError
        Not 1-D, fewer than 3, not finite, ``<= 0``, or ``>= pi``.  At exactly
        ``pi`` the two creases of the panel are antipodal and do not fix the
        panel's plane (its normal is undefined), so such folds are rejected.
    """
    try:
        alpha = np.asarray(sector_angles, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'sector_angles: {sector_angles!r} is not a list of numbers') \
            from None
    if alpha.ndim != 1 or alpha.size < 3:
        raise FoldInputError(f'sector_angles: need n >= 3 angles in a flat list, got shape '
                             f'{alpha.shape}')
    bad = np.flatnonzero(~np.isfinite(alpha))
    if bad.size:
        raise FoldInputError(f'sector_angles[{bad[0]}] = {float(alpha[bad[0]])} is not finite')
    bad = np.flatnonzero(alpha < TOLERANCE)
    if bad.size:
        raise FoldInputError(f'sector_angles[{bad[0]}] = {float(alpha[bad[0]])} rad must be > 0 '
                             f'(at least {TOLERANCE} rad, so that the panel has a plane)')
    bad = np.flatnonzero(alpha >= np.pi - TOLERANCE)
    if bad.size:
        i = bad[0]
        reason = ('is pi: its two creases are antipodal and do not fix the plane of panel '
                  f'{i}' if alpha[i] <= np.pi + TOLERANCE else 'exceeds pi (a major panel)')
        raise FoldInputError(f'sector_angles[{i}] = {float(alpha[i])} rad {reason}; sector angles '
                             'must lie in (0, pi)')
    return alpha


def _as_batch(values, width: int, name: str) -> np.ndarray:
    """Array of shape (..., width) from user input, or a FoldInputError naming ``name``."""
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError(f'{name}: {values!r} is not numeric') from None
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise FoldInputError(f'{name}: expected {width} values per deformation, got shape '
                             f'{arr.shape}')
    if not np.all(np.isfinite(arr)):
        raise FoldInputError(f'{name}: values must be finite')
    return arr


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
    """

    def __init__(self, fold: 'SingleVertexFold', diagonals: np.ndarray,
                 signs: np.ndarray) -> None:
        self.fold = fold
        self.diagonals = diagonals
        self._signs = signs

    @cached_property
    def singular(self) -> np.ndarray:
        """Which triangles are singular, shape (..., n - 2), bool."""
        return self.fold.stretch.singular(self.diagonals)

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
        return kinematics.crease_directions(fold.tree, fold.stretch.lengths(self.diagonals),
                                            self._signs)

    @cached_property
    def fold_angles(self) -> np.ndarray:
        """Fold angle of every crease, shape (..., n), rad in ``(-pi, pi]``."""
        return kinematics.fold_angles(self.crease_directions)

    @cached_property
    def panel_frames(self) -> np.ndarray:
        """Panel rotations in the base panel frame, shape (..., n, 3, 3)."""
        return kinematics.panel_frames(self.crease_directions)

    def __getitem__(self, index) -> 'Deformations':
        return Deformations(self.fold, self.diagonals[index], self._signs[index])


class SingleVertexFold:
    """A single-vertex rigid fold and its deformation space.

    Parameters
    ----------
    sector_angles : array_like, shape (n,)
        Panel angles at the apex, rad, each in ``(0, pi)``; panel ``i`` lies
        between creases ``i`` and ``i + 1``.
    tree : str or sequence of triples or ConstructionTree
        ``'fan:K'`` (default ``'fan:0'``), ``'i,j,k;...'`` or a triangle list.

    Raises
    ------
    FoldInputError
        Bad sector angles or tree.
    EmptyStretchError
        The spherical polygon cannot close: the fold has no deformation at all.
    """

    def __init__(self, sector_angles, tree: TreeSpec = 'fan:0') -> None:
        self.sector_angles = validate_sector_angles(sector_angles)
        self.n = len(self.sector_angles)
        self.tree = make_tree(tree, self.n)
        self.stretch = DStretch(self.sector_angles, self.tree)
        if self.stretch.is_empty:
            raise EmptyStretchError(
                'sector_angles ' + ', '.join(f'{a:.6g}' for a in np.degrees(self.sector_angles))
                + ' deg: DStretch is empty, the fold has no deformation at all (the spherical '
                'polygon of its panels cannot close)')

    @property
    def dof(self) -> int:
        """Degrees of freedom of the deformation space, ``n - 3``."""
        return self.n - 3

    @property
    def strata(self) -> int:
        """Number of strata (copies of DStretch, one per sign vector), ``2 ** (n - 2)``."""
        return 2 ** (self.n - 2)

    @property
    def developable(self) -> bool:
        """Whether the sector angles sum to ``2 pi`` (to 1e-9): the fold has a flat state."""
        return bool(abs(self.sector_angles.sum() - 2 * np.pi) <= TOLERANCE)

    @property
    def flat_foldable(self) -> bool:
        """Kawasaki: developable, even n and alternating sum of sector angles 0."""
        alternating = self.sector_angles[0::2].sum() - self.sector_angles[1::2].sum()
        return bool(self.developable and self.n % 2 == 0 and abs(alternating) <= TOLERANCE)

    def validate_signs(self, signs) -> np.ndarray:
        """Signs as an int8 array of shape (..., n - 2) with values in {-1, 0, +1}."""
        m = self.n - 2
        arr = _as_batch(signs, m, 'signs')
        if not np.all(np.isin(arr, (-1, 0, 1))):
            raise FoldInputError(f'signs: every sign must be -1, 0 or +1, got {arr.tolist()}')
        return arr.astype(np.int8)

    def sample(self, count: int = 1, method: str = 'fast',
               rng: Optional[np.random.Generator] = None,
               signs: Optional[Sequence[int]] = None) -> Deformations:
        """Draw ``count`` deformations.

        Parameters
        ----------
        count : int
            Number of deformations, ``1 .. MAX_SAMPLES``.
        method : {'fast', 'uniform', 'lp'}
            Sampler of the shape parameters, see :mod:`fold_planner.sampling`.
        rng : numpy.random.Generator or int, optional
            Source of randomness, or a seed (a fresh unseeded one by default).
        signs : sequence of int, shape (n - 2,), optional
            Signs (+1 / -1) for every sample; random when omitted.

        Returns
        -------
        Deformations
            ``.diagonals`` of shape (count, n - 3), ``.signs`` (count, n - 2).
            ``fast`` and ``uniform`` samples are interior (no singular
            triangle) unless DStretch itself has no interior.
        """
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) \
                or not 1 <= count <= MAX_SAMPLES:
            raise FoldInputError(f'count: {count!r} must be an integer in [1, {MAX_SAMPLES}]')
        if method not in sampling.METHODS:
            raise FoldInputError(f"method: {method!r} is not one of {', '.join(sampling.METHODS)}")
        try:
            rng = np.random.default_rng(rng)
        except (TypeError, ValueError):
            raise FoldInputError(f'rng: {rng!r} is neither a numpy Generator nor a seed') \
                from None
        if signs is None:
            sign_batch = rng.choice(np.array([-1, 1], dtype=np.int8), size=(count, self.n - 2))
        else:
            fixed = self.validate_signs(signs)
            if fixed.ndim != 1:
                raise FoldInputError(f'signs: give one sign vector of {self.n - 2} values for '
                                     f'all samples, got shape {fixed.shape}')
            if np.any(fixed == 0):
                raise FoldInputError('signs: give one +1 / -1 per triangle; sampled deformations '
                                     'are not singular, so 0 is not a possible sign')
            sign_batch = np.broadcast_to(fixed, (count, self.n - 2))
        beta = sampling.sample(self.stretch, int(count), method, rng)
        return Deformations(self, beta, sign_batch)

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
        """
        sign_arr = self.validate_signs(signs)
        if self.n == 3 and np.size(diagonals) == 0:     # no diagonals: one per sign vector
            diagonals = np.empty(sign_arr.shape[:-1] + (0,))
        beta = _as_batch(diagonals, self.n - 3, 'diagonals')
        if beta.shape[:-1] != sign_arr.shape[:-1]:
            raise FoldInputError(f'signs: batch shape {sign_arr.shape[:-1]} does not match '
                                 f'diagonals {beta.shape[:-1]}')
        self._check_inside(beta)
        result = Deformations(self, beta, sign_arr)
        loose = (sign_arr == 0) & ~result.singular
        if np.any(loose):
            t = int(np.argwhere(loose)[0][-1])
            raise FoldInputError(f'signs[{t}] = 0 but triangle {t} '
                                 f'{self.tree.triangles[t].tolist()} is not singular at these '
                                 'diagonals: give +1 or -1')
        return result

    def _check_inside(self, beta: np.ndarray) -> None:
        inside = self.stretch.contains(beta)
        if np.all(inside):
            return
        worst = np.argwhere(~inside)[0]
        row = beta[tuple(worst)] if beta.ndim > 1 else beta
        slack = self.stretch.slacks(row)
        t = int(np.argmin(slack.min(axis=-1)))
        where = (f'triangle {t} {self.tree.triangles[t].tolist()} misses a spherical triangle '
                 f'inequality by {-slack[t].min():.3g} rad' if slack.min() < -TOLERANCE
                 else 'a diagonal is outside [0, pi]')
        raise FoldInputError(f'diagonals {np.round(np.degrees(row), 6).tolist()} deg are outside '
                             f'DStretch: {where}')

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
        try:
            points = np.asarray(crease_directions, dtype=float)
        except (TypeError, ValueError):
            raise FoldInputError('crease_directions: not an array of 3-vectors') from None
        if points.ndim < 2 or points.shape[-2:] != (self.n, 3):
            raise FoldInputError(f'crease_directions: expected shape (..., {self.n}, 3), got '
                                 f'{points.shape}')
        norms = np.linalg.norm(points, axis=-1, keepdims=True)
        if not np.all(np.isfinite(points)) or np.any(norms < 1e-12):
            raise FoldInputError('crease_directions: vectors must be finite and non-zero')
        points = points / norms
        lengths = kinematics.edge_lengths(self.tree, points)
        miss = np.abs(lengths[..., :self.n] - self.sector_angles)
        if np.any(miss > atol):
            i = int(np.argwhere(miss > atol)[0][-1])
            raise FoldInputError(f'crease_directions: creases {i} and {(i + 1) % self.n} are '
                                 f'{np.max(miss[..., i]):.3g} rad off sector angle {i}')
        beta = lengths[..., self.n:]
        signs = np.sign(kinematics.triangle_determinants(self.tree, points)).astype(np.int8)
        return beta, np.where(self.stretch.singular(beta), 0, signs).astype(np.int8)
