"""Goals of a plan: the flat state, and deformations with given fold angles (inverse kinematics).

A fold-angle goal (creases and targets ``t``) is solved in the shape parameters (in the
polytope DStretch) and a stratum.  Fold angles and their exact Jacobian come from the
triangles' angles, without placement, and local solves are Levenberg-Marquardt steps kept
in DStretch (:mod:`fold_planner.planning.fold_jacobian`).  A target crease that is an ear of the
tree pins the ear's diagonal (spherical law of cosines) and sign (``sign(t)``); the pins
are met first and then held exactly while the other targets are solved on that slice, so
a fully folded ear (the ear singular, its diagonal at ``|alpha[c - 1] - alpha[c]|``) is
met to rounding; a pin at 0 or pi is super-singular in this tree.  Candidates: the start
in its own stratum, then in the sign patterns that miss least there, then samples; all
keep the start's signs except on the triangles at the target creases (only those change
the named fold angles).  Results are checked by forward kinematics.

**+-pi.**  Targets lie in ``[-pi, pi]`` (others are refused).  ``+pi`` (valley) and
``-pi`` (mountain) both ask for the crease fully folded, panels ``c - 1`` and ``c``
stacked: one configuration (residual ``pi - |rho|``); they differ by the side the motion
arrives from.  The returned stratum sets that side where a stratum can: every triangle at
the crease that is singular at the result gets the sign that makes ``rho`` tend to ``t``
from inside the stratum.  For an ear crease that is the ear's sign, which fixes the side
for any approach in the stratum; a crease that is not an ear can cross +-pi inside a
stratum, and there the side is set by the planner's path.  Messages keep -180 as -180.

**Misses.**  When no candidate meets the targets to ``IK_TOLERANCE``, the closest
deformation (least Euclidean norm of the wrapped fold-angle errors, all signs free) is
sought by Newton steps from the best of a wider uniform batch, ``PER_PATTERN`` per sign
pattern; :class:`GoalUnreachableError` reports its miss and fold angles.  The search is
multi-start, not a proof: "the closest deformation found".

**Scale.**  Every array is O(n) (the constraint matrix and Jacobians are sparse, steps solve
sparse KKT systems), and the candidate and closest-deformation loops call
:func:`fold_planner.budget.check` between solves.
"""

from dataclasses import dataclass
from typing import Iterator, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError, GoalUnreachableError, SuperSingularError
from fold_planner.inputs import fold_angle_targets, SHOWN
from fold_planner.planning.fold_jacobian import chebyshev_centre, least_squares, ON_FACE
from fold_planner.simplex.kinematics import CreaseAngles, ear_pin, wrap
from fold_planner.simplex.polytope import nearest_l1
from fold_planner.systems.vertex_fold import Deformations
from fold_planner.tolerances import IK_TOLERANCE, REGULAR, TOLERANCE

#: Samples that seed the choice of candidate strata.
SEED_SAMPLES = 256
#: Other sign patterns tried at the start point, and candidates tried in all (those, then
#: samples) to reach the targets besides the start's stratum.
START_PATTERNS = 3
EXTRA_STRATA = 8
#: Candidates refined when searching the closest deformation to an unreachable goal, and
#: how many of them may share a sign pattern (a stratum has several local minima).
CLOSEST_STARTS = 12
PER_PATTERN = 3
#: Uniform samples (times n) that seed that search: 4000 at n = 6, at least SEED_SAMPLES.
CLOSEST_SAMPLES = 24000
#: Iterations a reaching solve may take to halve its cost before it gives the candidate up.
_PATIENCE = 8
#: Fraction of the way to the Chebyshev centre a start point is moved (off singular faces).
_PUSH = 1e-3


@dataclass(frozen=True)
class FoldAngleGoal:
    """Target fold angles (rad) of some creases: ``{crease index: angle}``.

    ``+pi`` (valley) and ``-pi`` (mountain) ask for the crease fully folded; see
    :mod:`fold_planner.planning.targets`.  Angles must be finite and in ``[-pi, pi]``, creases
    distinct indices ``0 .. n - 1`` (pairs ``(crease, angle)`` are accepted too); the
    solvers check them (:func:`goal_targets`).
    """

    fold_angles: Union[Mapping[int, float], Sequence[Tuple[int, float]]]


class _Goal:
    """The targets of one goal on one fold: residuals, ear pins, forced signs, seeds."""

    def __init__(self, fold, creases: np.ndarray, target: np.ndarray) -> None:
        self.fold, self.creases, self.target = fold, creases, target
        self.a, self.b = fold.stretch.matrix                     # sparse, O(n) entries
        self.centre = fold.stretch.chebyshev_center[0] if fold.dof else np.empty(0)
        pins = [ear_pin(fold, int(c), float(t)) for c, t in zip(creases, target)]
        self.super_singular: Optional[SuperSingularError] = None
        for pin in pins:                    # an ear target that fixes a diagonal at 0 or pi
            if pin and not REGULAR < pin[1] < np.pi - REGULAR:
                low, high = fold.stretch.ranges[pin[0]]
                if low - TOLERANCE <= pin[1] <= high + TOLERANCE:
                    self.super_singular = self._super_singular(pin[0], pin[1], 'need')
        pinned = np.array([p is not None for p in pins], dtype=bool)
        self.pin_cols = np.array([p[0] for p in pins if p], dtype=int)
        self.pin_vals = np.array([p[1] for p in pins if p], dtype=float)
        ears = np.array([(p[2], np.sign(t)) for p, t in zip(pins, target) if p and t != 0],
                        dtype=int).reshape(-1, 2)
        self.ear_tris, self.ear_signs = ears[:, 0], ears[:, 1].astype(np.int8)
        self.all = CreaseAngles(fold, creases)
        self.free = CreaseAngles(fold, creases[~pinned])
        self.free_target = target[~pinned]
        self.relevant = np.setdiff1d(self.all.triangles, self.ear_tris)
        # DStretch with the pinned diagonals at their values, in the other diagonals
        self.free_cols = np.setdiff1d(np.arange(fold.dof), self.pin_cols)
        keep = np.diff(self.a[:, self.free_cols].tocsr().indptr) > 0
        self.slice_a = self.a[keep][:, self.free_cols]
        self.slice_b = (self.b - self.a[:, self.pin_cols] @ self.pin_vals)[keep]
        self._slice_centre: Optional[Tuple[Optional[np.ndarray]]] = None
        self.seeds: Optional[Deformations] = None

    def slice_interior(self) -> Optional[np.ndarray]:
        """An interior point of the pinned slice of DStretch (in the free diagonals), or None."""
        if not len(self.pin_cols):
            return self.centre
        if self._slice_centre is None:
            self._slice_centre = (chebyshev_centre(self.slice_a, self.slice_b),)
        return self._slice_centre[0]

    def forced(self, signs: np.ndarray) -> np.ndarray:
        """Signs with every pinned ear at the sign of its target; shape kept."""
        signs = np.array(signs, dtype=np.int8)
        signs[..., self.ear_tris] = self.ear_signs
        return signs

    def reach(self, x: np.ndarray, signs: np.ndarray) -> Optional[np.ndarray]:
        """A deformation of stratum ``signs`` meeting the targets, from ``x``, or None.

        First the pinned diagonals are set to their values with the least change of the
        others (in L1, one sparse LP: :func:`~fold_planner.simplex.stretch.nearest_l1`), then they
        are held there exactly and the free creases' fold angles are solved in the other
        diagonals: a pinned ear at 0 or +-pi is singular, and would couple its square root
        into the fold angles of its neighbours if it were still moving.
        """
        if self.fold.dof and np.unique(self.pin_cols).size == len(self.pin_cols) \
                == self.fold.dof:                          # every diagonal pinned: no LP
            x = np.empty(self.fold.dof)
            x[self.pin_cols] = self.pin_vals
            if not self.fold.stretch.contains(x):
                return None
        elif len(self.pin_cols):
            x = nearest_l1(self.a, self.b, x, self.pin_cols, self.pin_vals)
            if x is None:
                return None
        if not len(self.free.creases):
            return x

        def residual(y: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
            full = x.copy()
            full[self.free_cols] = y
            rho, jac = self.free.linearise(full, signs)
            return wrap(rho - self.free_target), jac[:, self.free_cols]

        y, r = least_squares(residual, x[self.free_cols], self.slice_a, self.slice_b,
                             self.slice_interior, _PATIENCE)
        if not np.all(np.abs(r) <= IK_TOLERANCE):
            return None
        x = x.copy()
        x[self.free_cols] = y
        return x

    def angles(self, x: np.ndarray, signs: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Wrapped fold-angle errors of all named creases (rad) and their Jacobian."""
        rho, jac = self.all.linearise(x, signs)
        return wrap(rho - self.target), jac

    def misses(self, beta: np.ndarray, signs: np.ndarray) -> np.ndarray:
        """Euclidean norm of the fold-angle errors, shape (...,), rad."""
        error = wrap(self.all.fold_angles(beta, signs) - self.target)
        return np.sqrt(np.sum(error ** 2, axis=-1))

    def candidates(self, start_beta: np.ndarray, start_signs: np.ndarray, rng,
                   reach: bool = True) -> Iterator[Tuple[np.ndarray, np.ndarray]]:
        """``(signs, start point)`` pairs: the start's stratum first.

        Then, when ``reach``, the start point in the ``START_PATTERNS`` sign patterns of
        the triangles at the target creases that miss least there (all patterns, or 64
        random ones), then samples by miss, one per pattern; else samples of a wider
        uniform batch, ``PER_PATTERN`` per pattern.  Signs are the start's elsewhere, and
        when reaching the pinned ears have the signs their targets need.
        """
        fold = self.fold
        fix = self.forced if reach else (lambda signs: np.array(signs, dtype=np.int8))
        relevant = self.relevant if reach else self.all.triangles
        own, x = fix(start_signs), _pushed(fold, start_beta)
        yield own, x
        if not fold.dof:
            yield fix(-start_signs), start_beta
            return
        if reach:
            k = len(relevant)
            bits = (np.arange(2 ** k)[:, None] >> np.arange(k)) & 1 if k <= 6 \
                else np.random.default_rng(k).integers(0, 2, (64, k))
            signs = np.repeat(own[None], len(bits), axis=0)
            signs[:, relevant] = 1 - 2 * bits
            yield from self._ranked(own, relevant, np.tile(x, (len(bits), 1)), signs,
                                    {own[relevant].tobytes(): 1}, 1, START_PATTERNS)
            if self.seeds is None:
                self.seeds = fold.sample(SEED_SAMPLES, rng=rng)
            batch = self.seeds
        else:
            count = int(np.clip(CLOSEST_SAMPLES // fold.n, SEED_SAMPLES, 4096))
            batch = fold.sample(count, method='uniform', rng=rng)
        yield from self._ranked(own, relevant, batch.diagonals, fix(batch.signs),
                                {own[relevant].tobytes(): 1} if reach else {},
                                1 if reach else PER_PATTERN)

    def _ranked(self, own: np.ndarray, relevant: np.ndarray, points: np.ndarray,
                signs: np.ndarray, seen: dict, per_pattern: int, limit: Optional[int] = None):
        """Candidates from ``points`` (N, n - 3) with ``signs`` (N, n - 2), by miss.

        Each has ``own`` signs except on ``relevant``; at most ``per_pattern`` per sign
        pattern (counted in ``seen``) and ``limit`` in all.
        """
        for k in np.argsort(self.misses(points, signs), kind='stable'):
            key = signs[k, relevant].tobytes()
            if seen.get(key, 0) < per_pattern:
                seen[key] = seen.get(key, 0) + 1
                mixed = own.copy()
                mixed[relevant] = signs[k, relevant]
                yield mixed, points[k]
                limit = None if limit is None else limit - 1
                if limit == 0:
                    return

    def finish(self, beta: np.ndarray, signs: np.ndarray,
               start_signs: np.ndarray) -> Tuple[np.ndarray, float]:
        """Signs of the result and its largest fold-angle error by forward kinematics.

        Triangles exactly singular at ``beta`` may take either sign without moving
        any crease: those at a fully folded target crease take the sign that makes
        the fold angle tend to the target from inside the stratum, the others keep
        the start's sign.
        """
        exact = np.min(self.fold.stretch.slacks(beta), axis=-1) <= ON_FACE
        out = np.where(exact, start_signs, signs).astype(np.int8)
        rows, tris = self.all.incidences()
        full = np.abs(self.target[rows]) == np.pi
        theta = self.all.triangle_angles(beta)
        side = np.sign(self.target[rows]) * np.where(theta == 0.0, 1, -1)
        choose = full & exact[tris] & ((theta == 0.0) | (theta == np.pi))
        out[tris[choose]] = side[choose]
        rho = Deformations(self.fold, beta, out).fold_angles[self.creases]
        return out, float(np.max(np.abs(wrap(rho - self.target))))

    def regular(self, beta: np.ndarray) -> bool:
        """Whether no diagonal is at 0 or pi (within TOLERANCE); else keep the reason."""
        near = np.flatnonzero((beta <= TOLERANCE) | (beta >= np.pi - TOLERANCE))
        if near.size and self.super_singular is None:
            self.super_singular = self._super_singular(near[0], beta[near[0]], 'are met')
        return not near.size

    def _super_singular(self, diagonal: int, value: float, verb: str) -> SuperSingularError:
        i, k = self.fold.tree.diagonals[diagonal].tolist()
        return SuperSingularError(
            f'goal: fold angles {_describe(self.creases, self.target)} {verb} diagonal '
            f'({i},{k}) of tree {self.fold.tree.label} at {np.degrees(value):.6g} deg: creases '
            f'{i} and {k} {"coincide" if value < 1.0 else "are opposite"} there, and '
            '(diagonals, signs) of this tree do not determine such a deformation; give the '
            f'fold a tree without the diagonal ({i},{k})')


def _pushed(fold, beta: np.ndarray) -> np.ndarray:
    """``beta`` moved ``_PUSH`` of the way to the Chebyshev centre (off singular faces)."""
    if not fold.dof:
        return beta
    return beta + _PUSH * (fold.stretch.chebyshev_center[0] - beta)


def solve_fold_angles(fold, goal: FoldAngleGoal, start_beta: np.ndarray,
                      start_signs: np.ndarray, rng=0) -> Tuple[np.ndarray, np.ndarray, float]:
    """A deformation inside DStretch whose named creases have the target fold angles.

    Parameters
    ----------
    fold : SingleVertexFold
    goal : FoldAngleGoal
    start_beta : ndarray, shape (n - 3,)
        Shape parameters of the start, rad, in DStretch; the search starts there.
    start_signs : ndarray of int8, shape (n - 2,)
        Stratum signs of the start, +1 / -1 (0 is read as +1).
    rng : numpy.random.Generator or int
        Source of the seeding samples (a fixed seed keeps plans repeatable).

    Returns
    -------
    beta : ndarray, shape (n - 3,)
        No diagonal within ``TOLERANCE`` of 0 or pi, so ``fold.forward`` accepts it.
    signs : ndarray of int8, shape (n - 2,)
        +1 / -1: the stratum the goal is approached in (module docstring).
    residual : float
        Largest fold-angle error by forward kinematics, rad (``<= IK_TOLERANCE``).

    Raises
    ------
    GoalUnreachableError
        No deformation found meets the targets; the message gives the Euclidean norm
        of the fold-angle errors of the closest deformation found and its fold angles.
    SuperSingularError
        The targets are met only where a diagonal of the fold's tree is at 0 or pi, so
        ``(beta, signs)`` of this tree cannot describe the deformation; the message
        names the diagonal.
    """
    creases, target = goal_targets(fold, goal)
    problem = _Goal(fold, creases, target)
    if problem.super_singular is not None:
        raise problem.super_singular
    start_signs = np.where(np.asarray(start_signs) < 0, -1, 1).astype(np.int8)
    start_beta = np.asarray(start_beta, dtype=float)
    for count, (signs, x0) in enumerate(problem.candidates(start_beta, start_signs, rng)):
        if count > EXTRA_STRATA:
            break
        budget.check()
        beta = problem.reach(x0, signs)
        if beta is not None:
            out, error = problem.finish(beta, signs, start_signs)
            if error <= IK_TOLERANCE and problem.regular(beta):
                return beta, out, error
    return _closest(problem, start_beta, start_signs, rng)


def _closest(problem: _Goal, start_beta: np.ndarray, start_signs: np.ndarray, rng):
    """The closest deformation from the best candidates: a result, or an error saying why.

    Every sign of the triangles at the target creases is free here (an ear's sign
    turns the fold angles of its neighbours too), and the cost's exact Hessian is used:
    at an unreachable goal the residuals stay large, where Gauss-Newton converges badly.
    """
    best = None
    for count, (signs, x0) in enumerate(problem.candidates(start_beta, start_signs, rng,
                                                           reach=False)):
        if count >= CLOSEST_STARTS:
            break
        budget.check()
        beta, _ = least_squares(lambda x: problem.angles(x, signs), x0, problem.a, problem.b,
                                lambda: problem.centre,
                                curvature=lambda x, r: problem.all.curvature(x, signs, r))
        out, error = problem.finish(beta, signs, start_signs)
        if error <= IK_TOLERANCE and problem.regular(beta):
            return beta, out, error
        rho = Deformations(problem.fold, beta, out).fold_angles[problem.creases]
        miss = float(np.linalg.norm(wrap(rho - problem.target)))
        if np.isfinite(miss) and (best is None or miss < best[0]):
            best = (miss, rho)
    described = _describe(problem.creases, problem.target)
    if best is None:
        raise GoalUnreachableError(f'goal: fold angles {described} are unreachable: no '
                                   'candidate deformation could be solved for them')
    miss, rho = best
    if miss <= IK_TOLERANCE and problem.super_singular is not None:
        raise problem.super_singular
    raise GoalUnreachableError(
        f'goal: fold angles {described} are unreachable: the closest deformation found '
        f'misses them by {miss:.9g} rad ({np.degrees(miss):.6g} deg; Euclidean norm of the '
        f'fold-angle errors), reaching {_describe(problem.creases, rho)}')


def goal_targets(fold, goal: FoldAngleGoal) -> Tuple[np.ndarray, np.ndarray]:
    """Validated creases (m,) and targets (m,) of a goal, rad in ``[-pi, pi]``
    (:func:`fold_planner.inputs.fold_angle_targets`)."""
    if not isinstance(goal, FoldAngleGoal):
        raise FoldInputError(f'goal: {goal!r} is not a FoldAngleGoal')
    return fold_angle_targets(goal.fold_angles, fold.n)


def _describe(creases: np.ndarray, angles: np.ndarray) -> str:
    """``'c: angle deg'`` for the first ``SHOWN`` creases, and how many there are."""
    text = ', '.join(f'{c}: {np.degrees(a):.6g} deg' for c, a in zip(creases[:SHOWN], angles))
    return text + (f', ... ({len(creases)} creases)' if len(creases) > SHOWN else '')
