"""Planning: paper example, invariants of every trajectory point, strata, goals, bad input.

These plans treat the fold as the paper does, as a spherical linkage (``physical=False``):
the paper's query 1 is a deformation whose panels 2 and 4 intersect, and random samples
penetrate about half the time.  Physical plans (assignments, no +-pi passage, no
penetration) are tested in test_physical_plans.py.
"""

import functools
import itertools

import numpy as np
import pytest

from conftest import (chain_closure_error, closure_error, PAPER_DEG, random_sector_angles,
                      random_tree)
from fold_planner import SingleVertexFold
from fold_planner.errors import FoldInputError, GoalUnreachableError, NoPathError
from fold_planner.geometry.spherical import central_angle
from fold_planner.planning import timing
from fold_planner.planning import planner
from fold_planner.planning.manhattan import moves
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.simplex import kinematics

plan = functools.partial(planner.plan, physical=False)

# The paper lists the signs of Fig. 6 with Tri(1,3,5) last; ours follow the tree's order,
# Tri(1,3,5) first: the paper's (a, b, c, d) is our (d, a, b, c).
QUERY_1 = (np.radians([60, 60, 80]), [1, -1, -1, -1])       # paper (-, -, -, +)
QUERY_2 = (np.radians([60, 60, 80]), [1, 1, 1, 1])          # paper (+, +, +, +)


def check_plan(result, vmax, amax):
    """Independent checks of a plan: every point, every sign change, the limits."""
    fold, traj = result.fold, result.trajectory
    points = kinematics.crease_directions(fold.tree, fold.stretch.lengths(traj.diagonals),
                                          traj.signs)
    sides = central_angle(points, np.roll(points, -1, axis=-2))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    assert np.all(fold.stretch.contains(traj.diagonals))
    rho = kinematics.fold_angles(points)
    wrapped = np.angle(np.exp(1j * (traj.positions - rho)))
    assert np.abs(wrapped).max() < 1e-9
    worst = max(chain_closure_error(fold.sector_angles, r) for r in traj.positions[::7])
    assert worst < 1e-9
    # signs change only where the flipped triangles are singular
    for j in np.flatnonzero(np.any(traj.signs[1:] != traj.signs[:-1], axis=-1)):
        flipped = traj.signs[j + 1] != traj.signs[j]
        assert np.all(fold.stretch.singular(traj.diagonals[j])[flipped])
        lengths = fold.stretch.lengths(traj.diagonals[j])
        after = kinematics.crease_directions(fold.tree, lengths, traj.signs[j + 1])
        assert np.allclose(points[j], after, atol=1e-9)
    for k in range(len(result.segments) - 1):
        flipped = result.segments[k].signs != result.segments[k + 1].signs
        assert np.all(result.waypoint_signs[k + 1][flipped] == 0)
    # limits at the points, and from finite differences of positions and times alone
    t = traj.time_from_start
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    assert np.all(np.abs(traj.velocities) <= vmax * (1 + 1e-9))
    assert np.all(np.abs(traj.accelerations) <= amax * (1 + 1e-9))
    rate = np.diff(traj.positions, axis=0) / np.diff(t)[:, None]
    assert np.all(np.abs(rate) <= vmax * 1.02)
    change = np.diff(rate, axis=0) / (0.5 * (t[2:] - t[:-2]))[:, None]
    assert np.all(np.abs(change) <= amax * 1.1)
    assert np.all(np.abs(traj.velocities[[0, -1]]) == 0)
    # continuous: no fold angle jumps between points, and no stall
    assert np.abs(np.diff(traj.positions, axis=0)).max() <= 1.5 * timing.RESOLUTION
    assert traj.duration <= 2.0 * traj.time_optimal_bound
    # only the stated creases move in each segment
    for k, seg in enumerate(result.segments):
        still = np.setdiff1d(np.arange(fold.n), seg.moving_creases)
        rows = np.flatnonzero(traj.segment == k)
        q = traj.positions[max(rows[0] - 1, 0):rows[-1] + 1]
        if still.size:
            assert np.ptp(q[:, still], axis=0).max() < 1e-9
    assert traj.duration >= traj.time_optimal_bound * (1 - 1e-9)


def test_paper_manhattan_path_to_flat_has_three_segments(paper_fold):
    result = plan(paper_fold, QUERY_1, 'flat', method='manhattan')
    assert len(result.segments) == 3
    assert np.allclose(np.degrees(result.waypoints),
                       [[60, 60, 80], [95, 60, 80], [95, 120, 80], [95, 120, 145]])
    # paper: (95, 60, 80), (0, -, -, +) and (95, 120, 80), (0, 0, -, +)
    assert result.waypoint_signs.tolist() == [[1, -1, -1, -1], [1, 0, -1, -1], [1, 0, 0, -1],
                                              [0, 0, 0, 0]]
    assert [s.moving_diagonals for s in result.segments] == [(0,), (1,), (2,)]
    assert [s.moving_creases for s in result.segments] == [(1, 2, 3, 5), (1, 3, 4, 5),
                                                           (0, 1, 3, 5)]
    check_plan(result, 1.0, 2.0)
    flat = np.angle(np.exp(1j * result.trajectory.positions[-1]))     # positions are unwrapped
    assert np.abs(flat).max() < 1e-6
    assert closure_error(paper_fold.sector_angles, result.trajectory.positions[-1]) < 1e-9


def test_state_at_moves_continuously_through_waypoints(paper_fold):
    result = plan(paper_fold, QUERY_1, QUERY_2, method='manhattan')
    traj = result.trajectory
    dt = 1e-3
    times = np.arange(0.0, traj.duration + dt, dt)
    states = [traj.state_at(t) for t in times]
    angles = paper_fold.forward(np.array([b for b, _ in states]),
                                np.array([s for _, s in states])).fold_angles
    steps = np.abs(np.angle(np.exp(1j * np.diff(angles, axis=0)))).max(axis=1)
    assert steps.max() <= 1.5 * 1.0 * dt            # max_velocity 1 rad/s
    assert np.allclose(states[0][0], QUERY_1[0]) and np.allclose(states[-1][0], QUERY_2[0])
    assert states[-1][1].tolist() == QUERY_2[1]


def test_paper_query_1_to_query_2_flips_at_singular_deformations(paper_fold):
    for method in ('linear', 'manhattan', 'auto'):
        result = plan(paper_fold, QUERY_1, QUERY_2, method=method)
        assert result.waypoint_signs[0].tolist() == QUERY_1[1]
        assert result.waypoint_signs[-1].tolist() == QUERY_2[1]
        assert np.allclose(result.waypoints[-1], QUERY_2[0])
        check_plan(result, 1.0, 2.0)
        flips = [k for k in range(len(result.segments) - 1)
                 if np.any(result.segments[k].signs != result.segments[k + 1].signs)]
        assert flips, 'triangles 1, 2, 3 must flip'
        assert result.segments[0].signs.tolist() == QUERY_1[1]
        assert result.segments[-1].signs.tolist() == QUERY_2[1]


@pytest.mark.parametrize('seed', [5, 101, 121])
def test_crossings_avoid_coincident_creases(seed):
    # an LP vertex can make a diagonal 0 or pi (two creases coincide or oppose), where the
    # fold angles jump; these cases did before the crossings kept a margin from 0 and pi
    rng = np.random.default_rng(seed)
    n = int(rng.integers(5, 16))
    fold = SingleVertexFold(random_sector_angles(rng, n, True))
    start, goal = fold.sample(2, rng=rng)
    check_plan(plan(fold, start, goal), 1.0, 2.0)


def test_linear_path_inside_one_stratum_is_one_segment(paper_fold):
    goal = (np.radians([90, 110, 140]), [1, -1, -1, -1])
    result = plan(paper_fold, QUERY_1, goal, method='linear')
    assert len(result.segments) == 1 and result.segments[0].moving_creases == tuple(range(6))
    check_plan(result, 1.0, 2.0)


def random_plans(seed, count):
    rng = np.random.default_rng(seed)
    for k in range(count):
        n = int(rng.integers(4, 31))
        developable = k % 2 == 0
        tree = ['fan:0', f'fan:{int(rng.integers(n))}', random_tree(rng, n)][k % 3]
        fold = SingleVertexFold(random_sector_angles(rng, n, developable), tree)
        batch = fold.sample(2, rng=rng)
        goal = 'flat' if developable and k % 4 == 0 else batch[1]
        vmax = rng.uniform(0.5, 2.0, n)
        amax = float(rng.uniform(0.5, 4.0))
        yield fold, batch[0], goal, ('auto', 'linear', 'manhattan')[k % 3], vmax, amax


@pytest.mark.parametrize('case', list(range(12)))
def test_random_plans_keep_every_invariant(case):
    fold, start, goal, method, vmax, amax = list(random_plans(7, 12))[case]
    try:
        result = plan(fold, start, goal, method=method, max_velocity=vmax,
                      max_acceleration=amax)
    except NoPathError as err:
        assert method == 'manhattan' and 'Manhattan' in str(err)
        result = plan(fold, start, goal, method='auto', max_velocity=vmax,
                      max_acceleration=amax)
    check_plan(result, vmax, amax)
    assert result.waypoint_signs[0].tolist() == start.signs.tolist()
    end = result.trajectory.diagonals[-1]
    target = result.waypoints[-1]
    assert np.allclose(end, target, atol=1e-12)
    if goal == 'flat':
        assert np.abs(np.angle(np.exp(1j * result.trajectory.positions[-1]))).max() < 1e-6
    else:
        assert result.waypoint_signs[-1].tolist() == goal.signs.tolist()


def test_near_singular_ends_slow_down_but_keep_the_limits(paper_fold):
    edge = np.radians([95 - 1e-7, 60, 80])
    for start, goal in ((QUERY_1, (edge, [1, 1, -1, -1])),
                        ((np.radians([95, 60, 80]), [1, 0, -1, -1]), QUERY_1)):
        result = plan(paper_fold, start, goal, max_velocity=0.5, max_acceleration=1.0)
        check_plan(result, 0.5, 1.0)
        steps = np.abs(np.diff(result.trajectory.positions, axis=0)).max()
        assert steps < 1.5 * timing.RESOLUTION


def disconnected_fold():
    """Three long links and a short one: triangle (0, 1, 2) can never degenerate."""
    return SingleVertexFold([1.0, 1.0, 1.0, 0.1])


def test_no_path_between_components_of_dspace():
    fold = disconnected_fold()
    # independent of the planner: sampled shapes never bring triangle 0 near singular
    slack = fold.stretch.slacks(fold.sample(5000, method='uniform', rng=3).diagonals)
    assert slack[:, 0].min() > 0.5
    assert fold.stretch.flippable.tolist() == [False, True]
    with pytest.raises(NoPathError, match='different components of DSpace'):
        plan(fold, ([1.0], [1, 1]), ([1.0], [-1, 1]))
    result = plan(fold, ([1.0], [1, 1]), ([1.0], [1, -1]))     # triangle 1 can flip
    check_plan(result, 1.0, 2.0)


def test_manhattan_order_exists_exactly_when_brute_force_finds_one():
    rng = np.random.default_rng(17)
    found = 0
    for _ in range(150):
        n = int(rng.integers(5, 9))
        fold = SingleVertexFold(random_sector_angles(rng, n, bool(rng.integers(2))),
                                random_tree(rng, n))
        start, goal = fold.sample(2, method='uniform', rng=rng).diagonals
        brute = False
        for order in itertools.permutations(range(n - 3)):
            corners = np.repeat(start[None], n - 3, axis=0)
            for k, j in enumerate(order):
                corners[k:, j] = goal[j]
            if np.all(fold.stretch.contains(corners)):
                brute = True
                break
        try:
            corners = moves(fold.stretch, start, goal, splits=0)
        except NoPathError:
            assert not brute
            continue
        found += 1
        assert brute and np.all(fold.stretch.contains(np.array(corners)))
        assert np.array_equal(corners[-1], goal)
        steps = np.diff(np.array([start] + corners), axis=0)
        assert np.all(np.sum(steps != 0, axis=1) == 1)
    assert 0 < found < 150


def test_manhattan_without_a_valid_order_reports_why():
    fold = SingleVertexFold(np.radians(PAPER_DEG))             # fan:0
    start = QUERY_1[0]
    flat = plan(fold, (start, [1, -1, -1, -1]), 'flat').waypoints[-1]
    blocked = r'no order of single-diagonal moves .*\(triangle 2 \[0, 3, 4\] breaks'
    with pytest.raises(NoPathError, match=blocked):
        moves(fold.stretch, start, flat, splits=0)
    corners = moves(fold.stretch, start, flat)                 # split into more moves
    assert np.all(fold.stretch.contains(np.array(corners)))
    assert all(np.sum(np.abs(b - a) > 1e-12) == 1 for a, b in zip([start] + corners, corners))


def test_manhattan_paths_exist_between_interior_points_of_large_folds():
    # interior points of a convex polytope are always joined by axis-parallel moves; the
    # staircase through the interior finds them where no direct order exists
    rng = np.random.default_rng(8)
    direct = 0
    for _ in range(10):
        n = int(rng.integers(14, 56))
        fold = SingleVertexFold(random_sector_angles(rng, n, True))
        start, goal = fold.sample(2, rng=rng).diagonals
        try:
            moves(fold.stretch, start, goal, splits=0)
            direct += 1
        except NoPathError:
            pass
        corners = np.array(moves(fold.stretch, start, goal))
        assert np.all(fold.stretch.contains(corners)) and np.array_equal(corners[-1], goal)
        steps = np.diff(np.concatenate([start[None], corners]), axis=0)
        assert np.all(np.sum(steps != 0, axis=1) == 1)
    assert direct < 10                 # most need the staircase


def test_fold_angle_goal_reaches_the_targets(paper_fold):
    goal = FoldAngleGoal({2: 0.5, 3: -0.2})
    result = plan(paper_fold, QUERY_1, goal)
    final = np.angle(np.exp(1j * result.trajectory.positions[-1]))
    assert abs(final[2] - 0.5) < 1e-6 and abs(final[3] + 0.2) < 1e-6
    assert result.ik_residual <= 1e-6
    check_plan(result, 1.0, 2.0)


def test_fold_angle_goal_out_of_reach_is_reported():
    # a generic flat-foldable 4-crease vertex always has |rho_0| == |rho_2|
    fold = SingleVertexFold(np.radians([80, 120, 100, 60]))
    rho = fold.sample(200, rng=0).fold_angles
    assert np.allclose(np.abs(rho[:, 0]), np.abs(rho[:, 2]), atol=1e-9)
    start = fold.sample(1, rng=1)[0]
    with pytest.raises(GoalUnreachableError, match='unreachable'):
        plan(fold, start, FoldAngleGoal({0: 1.0, 2: 0.5}))
    result = plan(fold, start, FoldAngleGoal({0: 1.0}))
    assert abs(np.angle(np.exp(1j * result.trajectory.positions[-1, 0])) - 1.0) < 1e-6
    assert abs(abs(result.trajectory.positions[-1, 2]) - 1.0) < 1e-6


def test_start_equal_to_goal_is_a_plan_at_rest(paper_fold):
    result = plan(paper_fold, QUERY_1, QUERY_1)
    assert result.segments == () and len(result.trajectory.time_from_start) == 1
    assert result.trajectory.duration == 0.0


@pytest.mark.parametrize('kwargs, field', [
    ({'method': 'zigzag'}, 'method'),
    ({'max_velocity': -1.0}, 'max_velocity'),
    ({'max_velocity': [1.0, 2.0]}, 'max_velocity'),
    ({'max_acceleration': float('nan')}, 'max_acceleration'),
    ({'resolution': 0.0}, 'resolution'),
    ({'joint_names': ['a']}, 'joint_names'),
    ({'goal': 'folded'}, 'goal'),
    ({'goal': FoldAngleGoal({9: 0.1})}, 'goal.fold_angles'),
    ({"goal": FoldAngleGoal({})}, "goal.fold_angles"),
    ({'goal': (np.radians([10, 10, 10]), [1, 1, 1, 1])}, 'goal: diagonals'),
    ({'start': (np.radians([60, 60]), [1, 1, 1, 1])}, 'start: diagonals'),
    ({'start': 'folded'}, 'start'),
])
def test_bad_input_names_the_field(paper_fold, kwargs, field):
    args = {'start': QUERY_1, 'goal': 'flat', **kwargs}
    with pytest.raises(FoldInputError, match=field):
        plan(paper_fold, **args)


def test_flat_goal_needs_a_developable_fold():
    fold = SingleVertexFold(np.radians([40, 50, 60, 70]))
    with pytest.raises(FoldInputError, match='developable'):
        plan(fold, fold.sample(1, rng=0)[0], 'flat')
