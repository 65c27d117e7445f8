"""Physical fold paths: super-singular flat and fully folded states, assignments, charts.

Every plan is checked independently (test/physical.py): sector angles, closure, fold angles
equal to the dihedral angles measured from the crease directions, the assignment at every
point, no +-pi passage, no two panels crossing (brute force), exact ends, continuity and
the limits.
"""

import itertools

import numpy as np
import pytest

from conftest import random_tree
from fold_planner import SingleVertexFold
from fold_planner.errors import FoldInputError, GoalUnreachableError, NoPathError
from fold_planner.errors import SuperSingularError
from fold_planner.planning.planner import plan
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.simplex.charts import best_triangulation, chart_for, tree_margin
from fold_planner.simplex.construction_tree import make_tree
from fold_planner.systems.folded_states import flat_folded
from fold_planner.systems.physical_states import physical_sample
from physical import check_physical_plan, dihedral_fold_angles

PI = np.pi
#: Vertices whose flat state has a diagonal spanning exactly pi in fan:0 (issue 8, item 1).
SYMMETRIC = ((90, 90, 90, 90), (60, 120, 120, 60), (30, 60, 90, 30, 60, 90), (45,) * 8)
#: Waterbomb base: creases at 0, 45, 135, 180, 225, 315 deg.
WATERBOMB = (45, 90, 45, 45, 90, 45)
WATERBOMB_TARGET = (PI, -PI, -PI, PI, -PI, -PI)          # midline V, diagonals M
#: A preliminary (square) base: 8 creases at 45 deg; the two diagonal half-creases in the
#: middle of the front and back faces (1 and 5) stay flat, the six others fold (Maekawa:
#: four valleys, two mountains).
SQUARE_BASE_TARGET = (PI, 0, PI, -PI, PI, 0, PI, -PI)


def goal(angles) -> FoldAngleGoal:
    return FoldAngleGoal(dict(enumerate(angles)))


@pytest.mark.parametrize('sectors', SYMMETRIC)
def test_flat_is_flat_when_a_diagonal_spans_pi(sectors):
    fold = SingleVertexFold(np.radians(sectors))
    flat = fold.flat()
    assert np.abs(flat.fold_angles).max() == 0
    assert np.abs(flat.crease_directions[:, 2]).max() < 1e-15
    assert np.abs(dihedral_fold_angles(flat.crease_directions)).max() < 1e-12
    assert np.any(flat.super_singular)          # in fan:0
    with pytest.raises(SuperSingularError, match=r'diagonals\[\d\] .* is super-singular'):
        fold.forward(flat.diagonals, flat.signs)


def test_charts_regular_at_flat_where_one_exists():
    for sectors in SYMMETRIC[1:]:
        fold = SingleVertexFold(np.radians(sectors))
        chart, margin = chart_for(fold, [fold.flat().crease_directions])
        assert margin > 0.5 and tree_margin(chart.tree, fold.flat().crease_directions) > 0.5
        assert np.all(~chart.flat().super_singular)
    fold = SingleVertexFold(np.radians(SYMMETRIC[0]))
    assert chart_for(fold, [fold.flat().crease_directions])[1] == 0    # 90-90-90-90: none


def all_triangulations(vertices):
    if len(vertices) < 3:
        yield []
        return
    i, k = vertices[0], vertices[-1]
    for m in range(1, len(vertices) - 1):
        for left in all_triangulations(vertices[:m + 1]):
            for right in all_triangulations(vertices[m:]):
                yield [(i, vertices[m], k)] + left + right


def test_max_min_triangulation_agrees_with_brute_force():
    rng = np.random.default_rng(3)
    for _ in range(30):
        n = int(rng.integers(4, 9))
        weight = rng.uniform(0, 1, (n, n))
        value, tris = best_triangulation(weight)
        make_tree([sorted(t) for t in tris], n)              # a valid triangulation

        def score(triangulation):
            pairs = [((t[0], t[1]), (t[1], t[2]), (t[0], t[2])) for t in triangulation]
            edges = {edge for triple in pairs for edge in triple}
            diagonals = [e for e in edges if (e[1] - e[0]) % n not in (1, n - 1)]
            return min((weight[a, c] for a, c in diagonals), default=np.inf)
        brute = max(score(t) for t in all_triangulations(list(range(n))))
        assert value == pytest.approx(brute) and score(tris) == pytest.approx(brute)


@pytest.mark.parametrize('sectors', SYMMETRIC)
def test_plans_to_flat_end_exactly_flat(sectors):
    fold = SingleVertexFold(np.radians(sectors))
    rng = np.random.default_rng(11)
    done = 0
    for _ in range(4):
        start = physical_sample(fold, rng)
        if np.any(np.abs(np.abs(start.fold_angles) - PI) < 1e-6):
            continue           # stacked panels: flat lies beyond a change of chart there
        result = plan(fold, start, 'flat')
        check_physical_plan(result, 'U' * fold.n)
        assert np.all(result.trajectory.positions[-1] == 0)
        assert np.abs(result.trajectory.crease_directions[-1][:, 2]).max() < 1e-12
        done += 1
    assert done >= 2


def test_issue_example_90x4_plan_has_a_sane_duration():
    fold = SingleVertexFold(np.radians([90, 90, 90, 90]))
    result = plan(fold, (np.radians([100]), [1, 1]), 'flat')
    check_physical_plan(result, 'UUUU')
    assert result.trajectory.duration < 5.0


@pytest.mark.parametrize('target, assignment', [
    ((0, PI, 0, PI), 'FVFV'), ((0, -PI, 0, -PI), 'UMUM'), ((PI, 0, PI, 0), 'VUVU')])
def test_90x4_folds_in_half_exactly(target, assignment):
    fold = SingleVertexFold(np.radians([90] * 4), assignment=assignment)
    result = plan(fold, 'flat', goal(target))
    check_physical_plan(result, assignment)
    assert np.array_equal(result.trajectory.positions[-1], target)


def test_a_partial_fully_folded_goal_is_completed_flat_folded():
    fold = SingleVertexFold(np.radians([90] * 4), assignment='UVUV')
    result = plan(fold, 'flat', FoldAngleGoal({1: PI, 3: PI}))
    check_physical_plan(result, 'UVUV')
    assert np.array_equal(result.trajectory.positions[-1], [0, PI, 0, PI])


def test_90x4_half_folds_of_opposite_signs_do_not_exist():
    fold = SingleVertexFold(np.radians([90] * 4))
    with pytest.raises(GoalUnreachableError, match='Maekawa'):
        plan(fold, 'flat', goal((0, PI, 0, -PI)))


@pytest.mark.parametrize('assignment, target', [
    ('VMMVMM', WATERBOMB_TARGET), ('MVVMVV', tuple(-a for a in WATERBOMB_TARGET)),
    ('UUUUUU', WATERBOMB_TARGET)])
def test_waterbomb_base_from_flat(assignment, target):
    fold = SingleVertexFold(np.radians(WATERBOMB), assignment=assignment)
    result = plan(fold, 'flat', goal(target))
    check_physical_plan(result, assignment)
    assert np.array_equal(result.trajectory.positions[-1], target)
    assert np.abs(result.trajectory.crease_directions[-1][:, 2]).max() < 1e-12
    # the flat state and the base are super-singular in fan:0: the plan changed chart
    assert len({s.chart.tree.spec for s in result.segments}) >= 2


def test_square_base_from_flat():
    assignment = ''.join('V' if a > 0 else 'M' if a < 0 else 'U' for a in SQUARE_BASE_TARGET)
    assert assignment == 'VUVMVUVM'
    fold = SingleVertexFold(np.radians([45] * 8), assignment=assignment)
    result = plan(fold, 'flat', goal(SQUARE_BASE_TARGET))
    check_physical_plan(result, assignment)
    assert np.array_equal(result.trajectory.positions[-1], SQUARE_BASE_TARGET)


def test_a_target_against_the_assignment_is_refused():
    fold = SingleVertexFold(np.radians(WATERBOMB), assignment='VVVVVV')
    with pytest.raises(FoldInputError, match=r'goal: crease 1 \(V\) reaches -180'):
        plan(fold, 'flat', goal(WATERBOMB_TARGET))


def degree4_branches(fold, count=4001):
    """Fold angles along each of the 4 strata of a 4-crease vertex, from flat (brute force)."""
    lo, hi = fold.stretch.ranges[0]
    flat = fold.flat().diagonals[0]
    beta = np.linspace(flat, hi if abs(flat - lo) < abs(flat - hi) else lo, count)[1:]
    for signs in itertools.product([1, -1], repeat=2):
        yield fold.forward(beta[:, None], np.broadcast_to(signs, (len(beta), 2))).fold_angles


def test_degree4_assignments_fold_rigidly_exactly_when_a_branch_keeps_them():
    sectors = np.radians([80, 120, 100, 60])
    for letters in itertools.product('MV', repeat=4):
        assignment = ''.join(letters)
        fold = SingleVertexFold(sectors, assignment=assignment)
        target = np.where(np.array(letters) == 'V', PI, -PI)
        exists = False          # a branch from flat keeping the signs, to that target
        for rho in degree4_branches(fold):      # the last point is +-pi: either sign
            keeps = np.all(np.where(np.array(letters) == 'V', rho[:-1] >= -1e-9,
                                    rho[:-1] <= 1e-9))
            ends = np.allclose(np.abs(rho[-1]), PI, atol=1e-3)
            exists |= bool(keeps and ends)
        try:
            flat_folded(fold, target)
        except GoalUnreachableError:
            assert not exists
            continue
        if exists:
            check_physical_plan(plan(fold, 'flat', goal(target)), assignment)
        else:
            with pytest.raises((NoPathError, FoldInputError)):
                plan(fold, 'flat', goal(target))


def test_random_physical_plans_are_valid_or_say_why():
    rng = np.random.default_rng(5)
    found = 0
    for k in range(12):
        n = int(rng.integers(4, 9))
        alpha = rng.uniform(0.4, 1.0, n)
        fold = SingleVertexFold(alpha * 2 * PI / alpha.sum(), random_tree(rng, n))
        start, end = physical_sample(fold, rng), physical_sample(fold, rng)
        try:
            result = plan(fold, start, end)
        except NoPathError as err:
            assert 'no valid path' in str(err) or 'no path' in str(err)
            continue
        check_physical_plan(result, 'U' * n, collisions_every=3)
        found += 1
    assert found >= 4


def test_flat_folded_states_close_or_say_why():
    fold = SingleVertexFold(np.radians([45] * 8))
    state = flat_folded(fold, SQUARE_BASE_TARGET)
    assert np.abs(state.crease_directions[:, 2]).max() == 0
    sides = np.arccos(np.clip(np.sum(state.crease_directions
                                     * np.roll(state.crease_directions, -1, axis=0), -1), -1, 1))
    assert np.allclose(sides, np.radians(45), atol=1e-12)
    with pytest.raises(GoalUnreachableError, match='odd number'):
        flat_folded(fold, (PI, 0, 0, 0, 0, 0, 0, 0))
    with pytest.raises(GoalUnreachableError, match='gap'):
        flat_folded(SingleVertexFold(np.radians([80, 120, 100, 60])), (PI, PI, 0, 0))
    with pytest.raises(FoldInputError, match='0 or \\+-pi'):
        flat_folded(fold, (1.0,) * 8)


def test_rounded_developable_input_is_developable():
    rounded = [0.785398, 0.523599, 1.134464, 0.872665, 1.22173, 1.745329]   # README, 6 dp
    fold = SingleVertexFold(rounded)
    assert fold.developable and fold.flat_foldable
    assert 0 < abs(fold.closure_snap) < 1e-5
    assert abs(fold.sector_angles.sum() - 2 * PI) < 1e-15


def test_a_sub_resolution_jump_at_a_chart_limit_is_refused():
    # the start lies on the branch (pi, t, pi, -t); the chart regular there is super-singular
    # at it, and its limit is (pi, 0, pi, 0): a 0.5 deg jump the resolution does not show
    fold = SingleVertexFold(np.radians([90] * 4))
    with pytest.raises(NoPathError, match='leads to another state'):
        plan(fold, (np.array([PI - 9e-3]), [1, -1]), 'flat')


@pytest.mark.parametrize('depth', [1e-2, 1e-3, 1e-5])
def test_nearly_flat_starts_plan_back_to_flat(depth):
    fold = SingleVertexFold(np.radians([90] * 4))
    result = plan(fold, (np.array([PI - depth]), [1, 1]), 'flat')
    check_physical_plan(result, 'UUUU')


def test_rounded_flat_foldable_input_folds_flat_exactly():
    fold = SingleVertexFold([0.785398, 0.523599, 1.134464, 0.872665, 1.22173, 1.745329])
    assert fold.flat_foldable and 0 < abs(fold.kawasaki_snap) < 1e-5
    valid = 0
    for signs in itertools.product([1, -1], repeat=6):
        try:
            state = flat_folded(fold, PI * np.array(signs))
        except GoalUnreachableError as err:
            maekawa = abs(sum(1 for s in signs if s > 0) - sum(1 for s in signs if s < 0))
            assert ('Maekawa' in str(err)) == (maekawa != 2)
            assert 'Maekawa' in str(err) or 'no layer order' in str(err)
            continue
        valid += 1
        p = state.crease_directions
        sides = np.arccos(np.clip(np.sum(p * np.roll(p, -1, axis=0), -1), -1, 1))
        assert np.abs(sides - fold.sector_angles).max() < 1e-12
    assert 0 < valid < 30      # of the 30 Maekawa sign vectors, those that also stack


def test_conical_flat_folded_states_follow_the_winding():
    saddle = SingleVertexFold(np.radians([90, 10, 90, 90, 100]))      # 380 deg, winding 1
    state = flat_folded(saddle, (0, PI, -PI, 0, 0))                    # one pleat: M = V
    assert np.abs(state.crease_directions[:, 2]).max() == 0
    with pytest.raises(GoalUnreachableError, match='as many of each'):
        pleats = SingleVertexFold(np.radians([90, 5, 90, 5, 90, 100]))
        flat_folded(pleats, (0, PI, PI, PI, PI, 0))
    with pytest.raises(GoalUnreachableError, match='wind 2 times'):
        flat_folded(SingleVertexFold(np.radians([90] * 8)), (0,) * 8)


def test_three_crease_flat_states_are_one_state():
    fold = SingleVertexFold(np.radians([120, 120, 120]))
    assert plan(fold, ([], [1]), ([], [-1])).segments == ()


def test_paths_through_an_intermediate_state_reach_more_fully_folded_targets():
    # flat to a stackable fully folded state of a generic flat-foldable degree-6 vertex
    # is not always one straight leg in a chart; through a sampled physical state it is
    fold = SingleVertexFold(np.radians([63.5, 72.7, 72.6, 35.9, 43.9, 71.4]))
    assert fold.flat_foldable
    reached = 0
    for signs in itertools.product([1, -1], repeat=6):
        if signs[0] < 0:
            continue               # the mirror images
        target = PI * np.array(signs)
        try:
            flat_folded(fold, target)
        except GoalUnreachableError:
            continue
        try:
            result = plan(fold, 'flat', goal(target))
        except NoPathError:
            continue
        check_physical_plan(result, 'U' * 6, collisions_every=4)
        reached += 1
    assert reached >= 3            # of 4 stackable targets; 1 without intermediate states


@pytest.mark.parametrize('sectors, assignment, targets', [
    ((45,) * 8, 'VUVMVUVM', {0: PI / 2, 3: -PI / 2}),
    (WATERBOMB, 'VMMVMM', {0: PI / 2}),
    (WATERBOMB, 'VMMVMM', {1: -PI / 2}),
])
def test_right_angle_targets_keep_the_assignment(sectors, assignment, targets):
    # inverse kinematics alone may meet a target on a state that breaks the assignment:
    # then it is seeded again from physical samples until a solution keeps it
    fold = SingleVertexFold(np.radians(sectors), assignment=assignment)
    result = plan(fold, 'flat', FoldAngleGoal(targets))
    check_physical_plan(result, assignment, collisions_every=3)
    final = result.trajectory.positions[-1]
    assert all(abs(final[c] - a) < 1e-9 for c, a in targets.items())
