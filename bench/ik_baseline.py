"""The fold-angle IK of commit 42762f8 (before issue 8), kept only as the benchmark baseline.

A frozen copy of ``fold_planner/planning/targets.py`` as it was: SQP over the shape
parameters with central finite differences of full forward kinematics for the
Jacobian and OSQP for constrained steps, one stratum at a time.  Do not use it
outside ``bench/ik_bench.py``.
"""

from typing import Optional, Tuple

import numpy as np
import osqp
import scipy.sparse

from fold_planner.errors import FoldInputError, GoalUnreachableError
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.systems.vertex_fold import Deformations

#: Largest fold-angle error of a solved fold-angle goal, rad.
IK_TOLERANCE = 1e-6
#: Samples that seed the choice of candidate strata.
SEED_SAMPLES = 256
#: Strata tried besides the start's.
EXTRA_STRATA = 3
_STEP = 1e-7
_PULL = 1e-3
_ITERATIONS = 40
#: ADMM iterations of one QP.
_QP_ITERATIONS = 400
#: Levenberg-Marquardt damping of the Gauss-Newton Hessian (keeps it regular).
_DAMPING = 1e-6


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


class _LeastSquares:
    """Fold-angle residuals of one stratum and the SQP that minimises them."""

    def __init__(self, fold, signs: np.ndarray, creases: np.ndarray, target: np.ndarray,
                 reference: np.ndarray) -> None:
        self.fold, self.signs, self.creases, self.target = fold, signs, creases, target
        self.reference = reference
        d = fold.dof
        a, b = fold.stretch.matrix
        self.a, self.b = a, b
        self.solver = osqp.OSQP()
        self.triu = np.tril_indices(d)        # CSC order of the upper triangle
        pattern = scipy.sparse.triu(np.ones((d, d)), format='csc')
        constraints = scipy.sparse.vstack([a, scipy.sparse.identity(d)], format='csc')
        self.solver.setup(pattern, np.zeros(d), constraints, np.full(constraints.shape[0], -1.0),
                          np.ones(constraints.shape[0]), verbose=False, eps_abs=1e-6,
                          eps_rel=1e-6, max_iter=_QP_ITERATIONS, polishing=False)

    def angles(self, beta: np.ndarray) -> np.ndarray:
        signs = np.broadcast_to(self.signs, beta.shape[:-1] + self.signs.shape)
        return Deformations(self.fold, beta, signs).fold_angles[..., self.creases]

    def residual(self, beta: np.ndarray) -> np.ndarray:
        return _wrap(self.angles(beta) - self.target)

    def jacobian(self, beta: np.ndarray) -> np.ndarray:
        d = len(beta)
        probes = beta + np.concatenate([np.eye(d), -np.eye(d)]) * _STEP
        rho = self.angles(probes)
        return (_wrap(rho[:d] - rho[d:]) / (2 * _STEP)).T

    def solve(self, beta: np.ndarray, pull: float) -> np.ndarray:
        """Trust-region SQP from ``beta`` with weight ``pull`` towards the reference."""
        stretch = self.fold.stretch
        d = len(beta)
        r = self.residual(beta)

        def cost(x, rx):
            return float(rx @ rx + pull * np.sum((x - self.reference) ** 2))

        current, radius = cost(beta, r), 0.2
        for _ in range(_ITERATIONS):
            if np.max(np.abs(r)) < 1e-3 * IK_TOLERANCE or radius < 1e-12:
                break
            jac = self.jacobian(beta)
            hess = 2 * (jac.T @ jac + (pull + _DAMPING) * np.eye(d))
            grad = 2 * (jac.T @ r + pull * (beta - self.reference))
            room = self.b - self.a @ beta
            step = _newton_step(hess, grad)
            if step is None or np.max(np.abs(step)) > radius or np.any(self.a @ step > room):
                # a constraint or the trust region is active: the QP
                self.solver.update(Px=hess[self.triu], q=grad,
                                   l=np.concatenate([np.full(len(room), -np.inf),
                                                     np.full(d, -radius)]),
                                   u=np.concatenate([room, np.full(d, radius)]))
                step = self.solver.solve(raise_error=False).x
            if step is None or not np.all(np.isfinite(step)):
                radius *= 0.25
                continue
            trial = stretch.retract(np.clip(beta + step, 0.0, np.pi))
            r_trial = self.residual(trial)
            value = cost(trial, r_trial)
            if value < current:
                beta, r, current = trial, r_trial, value
                radius = min(2 * radius, np.pi)
            else:
                radius *= 0.25
        return beta


def _newton_step(hess: np.ndarray, grad: np.ndarray) -> Optional[np.ndarray]:
    """The unconstrained minimiser of the local model, or None when it is not finite."""
    try:
        step = np.linalg.solve(hess, -grad)
    except np.linalg.LinAlgError:
        return None
    return step if np.all(np.isfinite(step)) else None


def solve_fold_angles(fold, goal: FoldAngleGoal, start_beta: np.ndarray,
                      start_signs: np.ndarray, rng=0) -> Tuple[np.ndarray, np.ndarray, float]:
    """Nearest deformation, inside DStretch, whose named creases have the target fold angles.

    Parameters
    ----------
    fold : SingleVertexFold
    goal : FoldAngleGoal
    start_beta : ndarray, shape (n - 3,)
    start_signs : ndarray of int8, shape (n - 2,)
        Stratum signs of the start, +1 / -1.
    rng : numpy.random.Generator or int
        Source of the seeding samples (a fixed seed keeps plans repeatable).

    Returns
    -------
    beta : ndarray, shape (n - 3,)
    signs : ndarray of int8, shape (n - 2,)
    residual : float
        Largest fold-angle error, rad (``<= IK_TOLERANCE``).

    Raises
    ------
    GoalUnreachableError
        No candidate stratum reaches the targets; the message gives the best residual.
    """
    creases, target = _targets(fold, goal)
    candidates = [(start_signs, start_beta)]
    if fold.dof:
        batch = fold.sample(SEED_SAMPLES, rng=rng)
        error = np.max(np.abs(_wrap(batch.fold_angles[:, creases] - target)), axis=-1)
        seen = {start_signs.tobytes()}
        for k in np.argsort(error, kind='stable'):
            key = batch.signs[k].tobytes()
            if key not in seen and len(candidates) <= EXTRA_STRATA:
                seen.add(key)
                candidates.append((batch.signs[k], batch.diagonals[k]))
    best = None
    for signs, beta0 in candidates:      # the start's stratum first, then by sample error
        problem = _LeastSquares(fold, signs, creases, target, start_beta)
        beta = problem.solve(problem.solve(beta0, _PULL), 0.0) if fold.dof else beta0
        error = float(np.max(np.abs(problem.residual(beta))))
        key = (error > IK_TOLERANCE, int(np.sum(signs != start_signs)), error)
        if best is None or key < best[0]:
            best = (key, beta, signs, error)
        if error <= IK_TOLERANCE:
            break
    _, beta, signs, error = best
    if error > IK_TOLERANCE:
        raise GoalUnreachableError(
            f'goal: fold angles {_describe(creases, target)} are unreachable: the closest '
            f'deformation found misses them by {error:.3g} rad '
            f'({np.degrees(error):.3g} deg)')
    return beta, signs.astype(np.int8), error


def _targets(fold, goal: FoldAngleGoal) -> Tuple[np.ndarray, np.ndarray]:
    if not goal.fold_angles:
        raise FoldInputError('goal.fold_angles: give at least one crease and its fold angle')
    creases, target = [], []
    for crease, angle in goal.fold_angles.items():
        if isinstance(crease, bool) or not isinstance(crease, (int, np.integer)) \
                or not 0 <= crease < fold.n:
            raise FoldInputError(f'goal.fold_angles: crease {crease!r} is not one of '
                                 f'0 .. {fold.n - 1}')
        if not np.isfinite(angle):
            raise FoldInputError(f'goal.fold_angles: crease {crease} angle {angle!r} is not '
                                 'finite')
        creases.append(int(crease))
        target.append(float(angle))
    return np.array(creases), _wrap(np.array(target))


def _describe(creases: np.ndarray, target: np.ndarray) -> str:
    return ', '.join(f'{c}: {np.degrees(a):.6g} deg' for c, a in zip(creases, target))
