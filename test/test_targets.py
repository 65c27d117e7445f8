"""Fold-angle goals: exact hits, fully folded targets, and honest misses.

Independent of how the solver works: the fold angles of a result are measured here, as
dihedral angles of the crease directions that ``fold.forward`` places, and the miss of an
unreachable goal is compared with a global search (dense uniform samples of DStretch in
all strata, the best of them refined by SLSQP).
"""

import re

import numpy as np
import pytest
import scipy.optimize

from conftest import PAPER_DEG, PAPER_TREE, random_sector_angles, random_tree
from fold_planner import Deformations, SingleVertexFold
from fold_planner.errors import GoalUnreachableError, SuperSingularError
from fold_planner.planning.targets import FoldAngleGoal, IK_TOLERANCE, solve_fold_angles

EXACT = 1e-9
P = np.pi


def _flat_pair(fold):
    """Shape parameters and signs (all 0) of the flat state in the fold's tree."""
    flat = fold.flat()
    return flat.diagonals, flat.signs


def dihedral_angles(points: np.ndarray) -> np.ndarray:
    """Fold angle of every crease from crease directions (..., n, 3), rad in [-pi, pi]."""
    before, after = np.roll(points, 1, axis=-2), np.roll(points, -1, axis=-2)
    n0 = np.cross(before, points)
    n1 = np.cross(points, after)
    n0 /= np.linalg.norm(n0, axis=-1, keepdims=True)
    n1 /= np.linalg.norm(n1, axis=-1, keepdims=True)
    return np.arctan2(np.sum(np.cross(n0, n1) * points, axis=-1), np.sum(n0 * n1, axis=-1))


def angle_errors(rho: np.ndarray, goal: dict) -> np.ndarray:
    """Per named crease, the distance of the fold angle from its target, rad.

    Modulo 2 pi; for a target of +-pi that is ``pi - |rho|``: the crease fully folded.
    """
    creases, targets = list(goal), np.array(list(goal.values()))
    return np.abs(np.angle(np.exp(1j * (rho[..., creases] - targets))))


def measured(fold: SingleVertexFold, beta: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Fold angles of ``fold.forward(beta, signs)``, checking that the panels keep their size."""
    points = fold.forward(beta, signs).crease_directions
    sides = np.arccos(np.clip(np.sum(points * np.roll(points, -1, axis=0), axis=-1), -1, 1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    return dihedral_angles(points)


def solve(fold: SingleVertexFold, goal: dict, start=None, rng=0):
    """Solve a goal that must be met: check the result and return it with its fold angles."""
    if start is None:
        start = fold.sample(1, rng=rng)[0]
        start = (start.diagonals, start.signs)
    beta, signs, residual = solve_fold_angles(fold, FoldAngleGoal(goal), *start)
    assert fold.stretch.contains(beta)
    assert set(np.unique(signs).tolist()) <= {-1, 1}
    rho = measured(fold, beta, signs)
    error = angle_errors(rho, goal)
    assert error.max() <= EXACT, (goal, rho)
    assert residual <= IK_TOLERANCE and abs(residual - error.max()) < 1e-12
    return beta, signs, rho


def random_goal(fold: SingleVertexFold, rng: np.random.Generator) -> dict:
    """1 to 3 creases at the fold angles of a sampled deformation (a random stratum)."""
    rho = fold.sample(1, rng=rng).fold_angles[0]
    creases = rng.choice(fold.n, size=int(rng.integers(1, min(3, fold.n) + 1)), replace=False)
    return {int(c): float(rho[c]) for c in creases}


@pytest.mark.parametrize('seed', range(4))
def test_reachable_random_goals_are_met_exactly(seed):
    rng = np.random.default_rng(seed)
    for k in range(12):
        n = int(rng.integers(4, 31))
        developable = k % 2 == 0
        tree = ['fan:0', random_tree(rng, n), f'fan:{int(rng.integers(n))}'][k % 3]
        fold = SingleVertexFold(random_sector_angles(rng, n, developable), tree)
        goal = random_goal(fold, rng)
        start = None
        if developable and k % 4 == 0:                 # from the flat state: all singular
            beta, signs = _flat_pair(fold)
            start = (beta, np.ones_like(signs))
        solve(fold, goal, start, rng=rng)


def test_three_crease_vertex_has_no_diagonal_to_solve():
    fold = SingleVertexFold(np.radians([100, 120, 110]))
    for signs in ([1], [-1]):
        rho = fold.forward(np.empty(0), signs).fold_angles
        solve(fold, {0: float(rho[0]), 2: float(rho[2])}, (np.empty(0), [-signs[0]]))


def ear_creases(fold: SingleVertexFold) -> dict:
    """Crease -> its ear triangle's index, for the creases that are ears of the tree."""
    n = fold.n
    ears = {}
    for t, tri in enumerate(fold.tree.triangles.tolist()):
        for c in tri:
            if sorted(((c - 1) % n, c, (c + 1) % n)) == tri:
                ears[c] = t
    return ears


def approaches_from_its_side(fold, beta, signs, crease, target) -> bool:
    """Inside the returned stratum, next to the result, the crease folds to the target's side."""
    inside = beta + 1e-4 * (fold.stretch.chebyshev_center[0] - beta)
    rho = measured(fold, inside, signs)[crease]
    return bool(np.sign(rho) == np.sign(target) and abs(rho) > P - 0.1)


FULLY_FOLDED = [
    ((80, 120, 100, 60), 'fan:0', [{c: s * P} for c in range(4) for s in (1, -1)]
     + [{0: P / 2}, {1: -P / 2}, {0: P, 1: -P}]),
    ((60, 120, 120, 60), 'fan:0', [{c: s * P} for c in range(4) for s in (1, -1)]
     + [{1: P / 2}, {0: P, 2: -P}]),
    (PAPER_DEG, PAPER_TREE, [{c: s * P} for c in range(6) for s in (1, -1)]
     + [{c: P, (c + 1) % 6: P / 2} for c in range(6)]
     + [{c: -P, (c + 2) % 6: P} for c in range(6)]
     + [{c: P / 2, (c + 3) % 6: -P / 2} for c in range(6)]),
    (PAPER_DEG, 'fan:0', [{c: s * P} for c in range(6) for s in (1, -1)]
     + [{c: -P, (c + 1) % 6: -P / 2} for c in range(6)]
     + [{0: P, 2: -P, 4: P / 2}]),
]


@pytest.mark.parametrize('degrees, tree, goals', FULLY_FOLDED)
def test_fully_folded_and_right_angle_targets_are_met_exactly(degrees, tree, goals):
    fold = SingleVertexFold(np.radians(degrees), tree)
    assert fold.flat_foldable
    ears = ear_creases(fold)
    for k, goal in enumerate(goals):
        flat = _flat_pair(fold)
        start = (flat[0], np.ones_like(flat[1])) if k % 3 == 0 else None
        beta, signs, _ = solve(fold, goal, start, rng=k)
        for crease, target in goal.items():
            if abs(target) == P and crease in ears:
                assert approaches_from_its_side(fold, beta, signs, crease, target), goal


def test_fully_folded_targets_where_the_tree_cannot_describe_them():
    # 60-120-120-60 in fan:1: folding any crease flat onto its neighbour puts creases 1 and
    # 3 together (their diagonal at 0): (diagonals, signs) of this tree do not say where the
    # rest of the vertex is, so the goal is refused rather than answered by a guess
    fold = SingleVertexFold(np.radians([60, 120, 120, 60]), 'fan:1')
    for goal in ({0: P}, {1: -P}, {2: P}):
        with pytest.raises(SuperSingularError, match=r'diagonal \(1,3\)'):
            solve_fold_angles(fold, FoldAngleGoal(goal), *_flat_pair(fold))


@pytest.mark.xfail(strict=True, reason='90-90-90-90 folds crease 0 alone only with creases 1 '
                   'and 3 opposite and 0 and 2 together or opposite: super-singular in both '
                   'trees of the square; fan:0 reaches only 0 or 180 deg at regular points '
                   'and the goal is reported unreachable (miss 90 deg) instead')
def test_square_vertex_right_angle_is_super_singular():
    fold = SingleVertexFold(np.radians([90, 90, 90, 90]))
    with pytest.raises(SuperSingularError):
        solve_fold_angles(fold, FoldAngleGoal({0: P / 2}), *_flat_pair(fold))


def global_miss(fold: SingleVertexFold, goal: dict, count: int = 100_000,
                starts: int = 12) -> float:
    """Least Euclidean norm of the fold-angle errors over DSpace, by brute force.

    Uniform samples over all strata; the best sample of each of the best ``starts``
    strata is refined by SLSQP on the linear DStretch constraints.
    """
    batch = fold.sample(count, method='uniform', rng=1)
    miss = np.linalg.norm(angle_errors(dihedral_angles(batch.crease_directions), goal), axis=-1)
    a, b = fold.stretch.matrix
    a = a.toarray()
    best, seen = float(miss.min()), set()
    for k in np.argsort(miss):
        if batch.signs[k].tobytes() in seen:
            continue
        seen.add(batch.signs[k].tobytes())
        signs = batch.signs[k]

        def cost(x):
            points = Deformations(fold, x, signs).crease_directions
            return float(np.sum(angle_errors(dihedral_angles(points), goal) ** 2))

        res = scipy.optimize.minimize(
            cost, batch.diagonals[k], method='SLSQP', options={'ftol': 1e-15, 'maxiter': 100},
            constraints=[{'type': 'ineq', 'fun': lambda x: b - a @ x, 'jac': lambda x: -a}])
        best = min(best, np.sqrt(cost(fold.stretch.retract(res.x))))
        if len(seen) == starts:
            break
    return best


UNREACHABLE = [
    # a generic flat-foldable degree-4 vertex keeps |rho_0| = |rho_2|: best 0.75 and 0.75
    ((80, 120, 100, 60), 'fan:0', {0: 1.0, 2: 0.5}, np.sqrt(2) / 4),
    # crease 3 folds flat only with creases 0 and 2 together, but diagonal (0,2) >= 20 deg:
    # |rho_3| <= 160 deg (spherical law of cosines)
    ((100, 80, 90, 90), 'fan:0', {3: -P}, np.radians(20)),
    ((100, 80, 90, 90), 'fan:0', {3: P, 1: 0.3}, None),
    ((70, 50, 60, 40, 55), 'fan:0', {1: P, 3: 1.0}, None),
    (PAPER_DEG, 'fan:0', {0: 0.1, 3: 2.5, 4: -2.9}, None),
]


@pytest.mark.parametrize('degrees, tree, goal, exact', UNREACHABLE)
def test_unreachable_goal_reports_the_closest_deformation(degrees, tree, goal, exact):
    fold = SingleVertexFold(np.radians(degrees), tree)
    start = fold.sample(1, rng=1)[0]
    with pytest.raises(GoalUnreachableError, match='unreachable') as caught:
        solve_fold_angles(fold, FoldAngleGoal(goal), start.diagonals, start.signs)
    message = str(caught.value)
    reported = float(re.search(r'misses them by ([0-9.e+-]+) rad', message).group(1))
    best = global_miss(fold, goal)
    assert abs(reported - best) <= 1e-6, (reported, best)
    if exact is not None:
        assert abs(reported - exact) <= 1e-6
    for crease, target in goal.items():      # targets as given: -180 stays -180
        assert f'{crease}: {np.degrees(target):.6g} deg' in message


def test_minus_180_is_shown_as_minus_180():
    fold = SingleVertexFold(np.radians([100, 80, 90, 90]))
    with pytest.raises(GoalUnreachableError, match=r'fold angles 3: -180 deg are unreachable'):
        solve_fold_angles(fold, FoldAngleGoal({3: -P}), *_flat_pair(fold))


@pytest.mark.parametrize('seed', range(2))
def test_dense_and_sparse_step_solves_agree(seed, monkeypatch):
    """The KKT systems of small steps are solved densely, large ones by sparse LU: the same
    systems solved both ways agree, and goals solved both ways are met.  (The solution set
    of a goal on a few creases is a manifold, so two exact solvers may end on two points of
    it: a goal met is the invariant, not the same point.)"""
    import scipy.sparse
    from fold_planner.planning import fold_jacobian
    rng = np.random.default_rng(40 + seed)
    for c, m, k in ((6, 2, 1), (20, 5, 3), (40, 1, 10)):
        root = rng.normal(size=(c, c))
        block = scipy.sparse.csr_matrix(root @ root.T + np.eye(c))
        jc, rc = (scipy.sparse.csr_matrix(rng.normal(size=(rows, c))) for rows in (m, k))
        rhs = rng.normal(size=c + m + k)
        solved = []
        for size in (10 ** 6, 0):
            monkeypatch.setattr(fold_jacobian, 'DENSE_KKT', size)
            solved.append(fold_jacobian._kkt_solve(block, jc, rc, rhs))
        assert np.abs(solved[0] - solved[1]).max() <= 1e-9 * np.abs(solved[0]).max()
    folds = [SingleVertexFold(random_sector_angles(rng, int(rng.integers(5, 12)), k % 2 == 0))
             for k in range(6)]
    goals = [random_goal(fold, rng) for fold in folds]
    for size in (fold_jacobian.DENSE_KKT, 0):
        monkeypatch.setattr(fold_jacobian, 'DENSE_KKT', size)
        for fold, goal in zip(folds, goals):
            start = fold.sample(1, rng=5)[0]
            beta, signs, _ = solve_fold_angles(fold, FoldAngleGoal(goal), start.diagonals,
                                               start.signs, rng=3)
            rho = Deformations(fold, beta, signs).fold_angles
            for crease, target in goal.items():
                assert abs(np.angle(np.exp(1j * (rho[crease] - target)))) <= 1e-7
