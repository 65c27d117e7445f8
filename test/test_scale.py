"""Folds at the crease cap, requests over budget, 3-crease folds and fold-angle goal ranges.

Invariants only: deformations are checked by measuring their crease directions (sector
angles reproduced, the loop closing, fold angles equal to the dihedral angles of the
panels), outcomes by their exception types.  Memory is measured with tracemalloc, never
time (speed figures are in ``bench/scale_bench.py``).
"""

import tracemalloc

import numpy as np
import pytest

from conftest import chain_closure_error
from fold_planner import budget, SingleVertexFold
from fold_planner.errors import FoldInputError, PlanningError
from fold_planner.patterns.collision import arc_crossings
from fold_planner.planning.planner import plan
from fold_planner.planning.targets import FoldAngleGoal, solve_fold_angles

N = budget.MAX_CREASES
P = np.pi
#: Bytes any operation below may allocate at n = MAX_CREASES: an (n - 3) x (n - 3) float
#: array alone is 32 MB, and the operations are O(n) up to a bounded chunk.
PEAK_BYTES = 20_000_000


def large_fold(developable: bool, seed: int = 0, n: int = N) -> SingleVertexFold:
    """Convex-ish random sector angles summing to 2 pi (or 2 pi - 0.3)."""
    alpha = np.random.default_rng(seed).uniform(0.5, 1.5, n)
    return SingleVertexFold(alpha * (2 * P - (0.0 if developable else 0.3)) / alpha.sum())


def dihedral_angles(points: np.ndarray) -> np.ndarray:
    """Fold angle of every crease from crease directions (..., n, 3), rad."""
    before, after = np.roll(points, 1, axis=-2), np.roll(points, -1, axis=-2)
    n0, n1 = np.cross(before, points), np.cross(points, after)
    n0 /= np.linalg.norm(n0, axis=-1, keepdims=True)
    n1 /= np.linalg.norm(n1, axis=-1, keepdims=True)
    return np.arctan2(np.sum(np.cross(n0, n1) * points, axis=-1), np.sum(n0 * n1, axis=-1))


def check_state(fold: SingleVertexFold, points: np.ndarray, rho: np.ndarray) -> None:
    """Sector angles reproduced, loop closed, fold angles = measured dihedral angles."""
    cos = np.sum(points * np.roll(points, -1, axis=-2), axis=-1)
    sides = np.arccos(np.clip(cos, -1.0, 1.0))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    assert chain_closure_error(fold.sector_angles, rho) < 1e-9
    assert np.abs(np.angle(np.exp(1j * (dihedral_angles(points) - rho)))).max() < 1e-9


def peak_bytes(action) -> int:
    """Largest memory traced while ``action()`` runs, bytes."""
    tracemalloc.start()
    try:
        action()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.parametrize('developable', [True, False])
def test_a_fold_at_the_cap_works_and_stays_valid(developable):
    fold = large_fold(developable)
    assert fold.n == N and fold.strata == 2 ** (N - 2) and fold.strata_text == f'2^{N - 2}'
    ranges = fold.stretch.ranges
    assert ranges.shape == (N - 3, 2) and np.all(ranges[:, 0] <= ranges[:, 1])
    centre, radius = fold.stretch.chebyshev_center
    assert fold.stretch.contains(centre) and radius > 0
    batch = fold.sample(2, rng=np.random.default_rng(1))
    for k in range(2):
        check_state(fold, batch.crease_directions[k], batch.fold_angles[k])
        again = fold.forward(batch.diagonals[k], batch.signs[k])
        assert np.abs(again.fold_angles - batch.fold_angles[k]).max() < 1e-9
    if developable:
        flat = fold.flat()
        assert np.abs(flat.crease_directions[:, 2]).max() < 1e-12
        assert np.all(flat.fold_angles == 0)


def test_operations_at_the_cap_use_bounded_memory():
    fold = large_fold(True, seed=2)
    start = fold.sample(1, rng=3)[0]
    flat = fold.flat()
    actions = [lambda: large_fold(True, seed=4), lambda: large_fold(False, seed=5).stretch.ranges,
               lambda: fold.forward(start.diagonals, start.signs).fold_angles,
               lambda: arc_crossings(flat.crease_directions),
               lambda: solve_fold_angles(fold, FoldAngleGoal({N // 3: 0.4}), start.diagonals,
                                         start.signs)]
    for action in actions:
        assert peak_bytes(action) < PEAK_BYTES


def test_a_fold_angle_goal_at_the_cap_is_met():
    fold = large_fold(False, seed=6)
    start = fold.sample(1, rng=7)[0]
    for goal in ({N // 2: 0.4}, {1: -2.5}, {0: 1.0, 7: -0.3}):
        beta, signs, residual = solve_fold_angles(fold, FoldAngleGoal(goal), start.diagonals,
                                                  start.signs)
        state = fold.forward(beta, signs)
        check_state(fold, state.crease_directions, state.fold_angles)
        measured = dihedral_angles(state.crease_directions)
        for crease, target in goal.items():
            assert abs(measured[crease] - target) < 1e-9


def test_a_plan_to_flat_at_the_cap_ends_flat():
    fold = large_fold(True, seed=8)
    near = solve_fold_angles(fold, FoldAngleGoal({N // 2: 0.05}), *_flat_start(fold))
    result = plan(fold, (near[0], near[1]), 'flat', physical=False)
    assert np.abs(result.trajectory.positions[-1]).max() < 1e-9


def _flat_start(fold):
    flat = fold.flat()
    return flat.diagonals, np.where(flat.signs == 0, 1, flat.signs)


@pytest.mark.parametrize('n', [N + 1, 100_000])
def test_more_creases_than_the_cap_are_refused(n):
    with pytest.raises(FoldInputError, match='sector_angles') as err:
        SingleVertexFold(np.full(n, 2 * P / n))
    assert f'{n}' in str(err.value).replace(',', '') and f'{N}' in str(err.value)


def test_samples_over_budget_are_refused_before_any_work():
    fold = large_fold(True, seed=9, n=1000)
    count = budget.MAX_SAMPLE_WORK // 1000 + 1
    with pytest.raises(FoldInputError, match='count'):
        fold.sample(count)
    with pytest.raises(FoldInputError, match='count'):
        fold.sample(100, method='lp')


def test_long_batches_stop_when_cancelled():
    fold = large_fold(True, seed=10, n=500)
    start = fold.sample(1, rng=0)[0]
    requests = [lambda: fold.sample(2000, rng=1), lambda: fold.sample(300, 'uniform', rng=1),
                lambda: fold.sample(2000, rng=1).crease_directions,
                lambda: solve_fold_angles(fold, FoldAngleGoal({250: 0.3}), start.diagonals,
                                          start.signs)]
    for request in requests:
        with budget.limit(None) as limit:
            limit.cancel('test')
            with pytest.raises(budget.WorkStopped):
                request()


THREE = [[2.0, 2.0, 2 * P - 4.0],          # developable: flat only
         [1.0, 1.2, 1.4], [0.5, 0.6, 0.7],  # conical
         [1.0, 1.2, 2.2]]                  # a singular triangle: sector 2 = sectors 0 + 1


@pytest.mark.parametrize('alpha', THREE)
def test_three_crease_folds_answer_every_kind_of_goal(alpha):
    fold = SingleVertexFold(alpha)
    state = fold.sample(1, rng=0)[0]
    rho = state.fold_angles
    starts = [(state.diagonals, state.signs)] + (['flat'] if fold.developable else [])
    goals = ['flat', (state.diagonals, state.signs), (state.diagonals, -state.signs),
             FoldAngleGoal({0: float(rho[0])}), FoldAngleGoal({0: -float(rho[0])}),
             FoldAngleGoal(dict(enumerate(rho.tolist()))), FoldAngleGoal({1: 0.5}),
             FoldAngleGoal({2: P}), FoldAngleGoal({2: -P}), FoldAngleGoal({0: 0.0})]
    for start in starts:
        for goal in goals:
            try:
                result = plan(fold, start, goal)
            except (PlanningError, FoldInputError) as err:
                assert str(err)
                continue
            end = result.trajectory.crease_directions[-1]
            check_state(fold, end, result.trajectory.positions[-1])
            if isinstance(goal, FoldAngleGoal):
                for crease, target in goal.fold_angles.items():
                    assert abs(np.angle(np.exp(1j * (dihedral_angles(end)[crease] - target)))) \
                        < 1e-9 or abs(target) == P


@pytest.mark.parametrize('target', [P, -P, P + 1e-7, -P - 1e-7])
def test_fold_angle_goals_at_plus_minus_pi_are_accepted(target):
    fold = SingleVertexFold(np.radians([80, 120, 100, 60]))
    try:
        beta, signs, _ = solve_fold_angles(fold, FoldAngleGoal({1: target}),
                                           *_flat_start(fold))
    except PlanningError:
        return
    measured = dihedral_angles(fold.forward(beta, signs).crease_directions)[1]
    assert abs(abs(measured) - P) < 1e-9


@pytest.mark.parametrize('goal, text', [
    ({0: P + 1e-3}, r'fold_angles\[0\]'), ({1: -P - 1e-3}, r'fold_angles\[1\]'),
    ({2: float('nan')}, r'fold_angles\[2\]'), ({0: float('inf')}, r'fold_angles\[0\]'),
    ({0: -1e300}, r'fold_angles\[0\]'), ({0: 'x'}, r'fold_angles\[0\]'),
    ({0: None}, r'fold_angles\[0\]'), ({4: 0.1}, 'crease 4'), ({-1: 0.1}, 'crease -1'),
    ({1.0: 0.1}, 'crease 1.0'), ({True: 0.1}, 'crease True'), ({}, 'at least one'),
    ([(1, 0.1), (1, 0.2)], 'named twice'), ([1, 2], 'crease index'),
])
def test_bad_fold_angle_goals_are_refused(goal, text):
    fold = SingleVertexFold(np.radians([80, 120, 100, 60]))
    for solve in (lambda g: solve_fold_angles(fold, g, *_flat_start(fold)),
                  lambda g: plan(fold, 'flat', g)):
        with pytest.raises(FoldInputError, match=text) as err:
            solve(FoldAngleGoal(goal))
        if 'fold_angles[' in text.replace('\\', ''):
            assert '[-pi, pi]' in str(err.value)


def test_messages_of_huge_folds_stay_short():
    fold = large_fold(True, seed=11)
    with pytest.raises(FoldInputError) as err:
        fold.forward(np.full(N - 3, 3.0), np.ones(N - 2))
    assert len(str(err.value)) < 500
    with pytest.raises(FoldInputError, match='DStretch is empty') as err:
        SingleVertexFold(np.r_[3.1, np.full(N - 1, 1e-4)])         # a panel longer than the rest
    assert len(str(err.value)) < 500
