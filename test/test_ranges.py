"""Request ranges (issue 9): every numeric input of a plan is checked against its documented
range before any work, and nothing accepted yields NaN, inf, times out of order, a step
longer than the resolution, or a numpy warning.

Extremes of every range are planned with warnings turned into errors; values just
outside them, and values that are no numbers at all, are refused naming the field and the
range, also when the start is the goal.  The CLI refuses them with status 2 and one line.
"""

import json
import subprocess
import sys
import warnings

import numpy as np
import pytest

import fold_bases as fb
from conftest import PAPER_DEG, PAPER_TREE, random_sector_angles
from fold_planner import budget, SingleVertexFold
from fold_planner.cli import main
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.planning import planner, timing
from fold_planner.planning.speed_profile import MIN_INTERVAL
from fold_planner.planning.targets import FoldAngleGoal
from fold_planner.systems.physical_states import physical
from test_controller_spline import check_controller

QUERY_1 = (np.radians([60, 60, 80]), [1, -1, -1, -1])
RANGES = {'max_velocity': (timing.VELOCITY_RANGE, 'rad/s'),
          'max_acceleration': (timing.ACCELERATION_RANGE, 'rad/s^2'),
          'resolution': (timing.RESOLUTION_RANGE, 'rad')}


@pytest.fixture
def paper_fold() -> SingleVertexFold:
    return SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE)


@pytest.fixture(autouse=True)
def no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        yield


#: Most points whose controller splines are checked (the check costs about 2 KB a point).
SPLINE_POINTS = 20_000


def check_trajectory(traj, vmax, amax, resolution: float) -> None:
    """Times from 0, strictly increasing and finite; no step over ``resolution`` (measured);
    every point within the limits, and the controller's splines too (up to SPLINE_POINTS)."""
    t = traj.time_from_start
    assert t[0] == 0.0 and np.all(np.isfinite(t))
    assert np.diff(t).min() >= MIN_INTERVAL * (1 - 1e-9)
    assert np.abs(np.diff(traj.positions, axis=0)).max() <= resolution
    assert np.isfinite(traj.duration) and np.isfinite(traj.time_optimal_bound)
    n = traj.positions.shape[1]
    vmax, amax = np.broadcast_to(vmax, (n,)), np.broadcast_to(amax, (n,))
    assert np.all(np.abs(traj.velocities) <= vmax * (1 + 1e-9))
    assert np.all(np.abs(traj.accelerations) <= amax * (1 + 1e-9))
    if len(t) <= SPLINE_POINTS:
        check_controller(traj, vmax, amax)


def _outside(bounds):
    low, high = bounds
    return [low * (1 - 1e-9), high * (1 + 1e-9), 0.0, -low, np.nan, np.inf, -np.inf, 1e-300,
            1e300]


BAD_VALUES = [(field, value) for field, (bounds, _) in RANGES.items()
              for value in _outside(bounds)] + [
    ('max_velocity', 'fast'), ('max_velocity', [1.0, 2.0]), ('max_velocity', [[1.0]]),
    ('max_velocity', 1j), ('max_velocity', {}), ('max_velocity', [1.0] * 5 + [np.nan]),
    ('max_acceleration', []), ('max_acceleration', None), ('max_acceleration', 10 ** 400),
    ('resolution', [0.02]), ('resolution', 'fine'), ('resolution', None),
    ('resolution', np.array([0.01, 0.02])), ('joint_names', 'abcdef'),
    ('joint_names', ['a'] * 6), ('joint_names', [1, 2, 3, 4, 5, 6]), ('method', ['auto']),
    ('rng', -1), ('rng', 'seed'), ('physical', 'yes')]


@pytest.mark.parametrize('goal', ['start', 'flat'])
@pytest.mark.parametrize('field, value', BAD_VALUES)
def test_bad_values_are_refused_naming_the_field_even_at_rest(paper_fold, field, value, goal):
    with pytest.raises(FoldInputError, match=field) as caught:
        planner.plan(paper_fold, QUERY_1, QUERY_1 if goal == 'start' else 'flat',
                     **{'physical': False, field: value})
    bounds, unit = RANGES.get(field, ((None, None), None))
    if bounds[0] is not None and np.ndim(value) == 0 and isinstance(value, float):
        assert f'[{bounds[0]:g}, {bounds[1]:g}] {unit}' in str(caught.value)


@pytest.mark.parametrize('vmax', timing.VELOCITY_RANGE)
@pytest.mark.parametrize('amax', timing.ACCELERATION_RANGE)
@pytest.mark.parametrize('resolution', timing.RESOLUTION_RANGE)
def test_the_extremes_of_every_range_plan_sane_trajectories(paper_fold, vmax, amax,
                                                            resolution):
    for method in ('linear', 'manhattan'):
        result = planner.plan(paper_fold, QUERY_1, 'flat', method=method, max_velocity=vmax,
                              max_acceleration=amax, resolution=resolution, physical=False)
        check_trajectory(result.trajectory, vmax, amax, resolution)


def test_per_crease_limits_at_both_ends_of_their_ranges(paper_fold):
    vmax = np.array(timing.VELOCITY_RANGE * 3)
    amax = np.array(timing.ACCELERATION_RANGE[::-1] * 3)
    result = planner.plan(paper_fold, QUERY_1, 'flat', max_velocity=vmax,
                          max_acceleration=amax, physical=False)
    check_trajectory(result.trajectory, vmax, amax, timing.RESOLUTION)


@pytest.mark.parametrize('seed', range(6))
def test_random_physical_plans_honour_the_resolution_exactly(seed):
    rng = np.random.default_rng(seed)
    fold = SingleVertexFold(random_sector_angles(rng, int(rng.integers(5, 9)), True))
    batch = fold.sample(64, rng=rng)
    start, other = (batch[int(k)] for k in np.flatnonzero(physical(batch))[:2])
    low, high = np.log(timing.RESOLUTION_RANGE)
    resolution = float(np.exp(rng.uniform(low, high)))
    vmax, amax = rng.uniform(0.3, 2.0, fold.n), rng.uniform(0.5, 5.0, fold.n)
    for goal in ('flat', other):
        try:
            result = planner.plan(fold, start, goal, max_velocity=vmax,
                                  max_acceleration=amax, resolution=resolution)
        except NoPathError:
            continue
        check_trajectory(result.trajectory, vmax, amax, resolution)


@pytest.mark.parametrize('passes', [0, 1])
def test_the_resolution_holds_with_fewer_regridding_passes(paper_fold, monkeypatch, passes):
    monkeypatch.setattr(timing, '_PASSES', passes)      # steps too long are split instead
    for resolution in (1e-4, 0.02, 0.5):
        result = planner.plan(paper_fold, QUERY_1, 'flat', method='manhattan',
                              resolution=resolution, physical=False)
        check_trajectory(result.trajectory, 1.0, 2.0, resolution)


def test_a_jump_is_no_path_however_fine_the_sampling(paper_fold):
    result = planner.plan(paper_fold, QUERY_1, 'flat', method='linear', physical=False)
    signs = np.array([s.signs for s in result.segments])
    elsewhere = result.state_at(0.5 * result.trajectory.duration)      # not the path's end
    assert np.abs(elsewhere.fold_angles - result.goal.fold_angles).max() > 1.0
    for resolution in timing.RESOLUTION_RANGE:
        with pytest.raises(NoPathError, match='jumps'):
            timing.parametrise(paper_fold, result.waypoints, signs, np.ones(6),
                               np.full(6, 2.0), planner.default_joint_names(6), resolution,
                               ends=(result.start, elsewhere))


def test_too_many_points_are_refused_with_the_figure_never_coarsened(paper_fold, monkeypatch):
    fine = planner.plan(paper_fold, QUERY_1, 'flat', resolution=1e-3, physical=False)
    needed = len(fine.trajectory.time_from_start)
    turn = np.angle(np.exp(1j * (fine.goal.fold_angles - fine.start.fold_angles)))
    fewest = int(np.ceil(np.abs(turn).max() / 1e-3)) + 1       # no path needs fewer
    assert fewest < needed
    for cap in (fewest - 1, needed - 1):                        # up front, and when known
        monkeypatch.setattr(timing, 'MAX_TRAJECTORY_POINTS', cap)
        figure = f'resolution: .* trajectory points .*budget of {cap:.4g}'
        with pytest.raises(FoldInputError, match=figure):
            planner.plan(paper_fold, QUERY_1, 'flat', resolution=1e-3, physical=False)
    monkeypatch.setattr(timing, 'MAX_TRAJECTORY_POINTS', needed)
    again = planner.plan(paper_fold, QUERY_1, 'flat', resolution=1e-3, physical=False)
    assert len(again.trajectory.time_from_start) == needed
    check_trajectory(again.trajectory, 1.0, 2.0, 1e-3)


def test_at_many_creases_a_fold_angle_goal_is_planned_within_the_point_cap():
    n = 1000                        # a staircase of n - 3 moves needs >= 8 (n - 3) points
    rng = np.random.default_rng(5)
    alpha = rng.uniform(0.5, 1.5, n)
    fold = SingleVertexFold(alpha * (2 * np.pi - 0.3) / alpha.sum())
    start = fold.sample(1, rng=1)[0]
    assert 8 * (n - 3) > timing.point_cap(n)
    result = planner.plan(fold, start, FoldAngleGoal({1: 0.5}), physical=False)
    assert len(result.trajectory.time_from_start) <= timing.point_cap(n)
    assert abs(result.goal.fold_angles[1] - 0.5) < 1e-6
    steps = np.abs(np.diff(result.trajectory.positions, axis=0)).max()
    assert steps <= timing.RESOLUTION * (1 + 1e-9)


def test_the_point_cap_shrinks_with_the_creases():
    assert timing.point_cap(8) == timing.MAX_TRAJECTORY_POINTS
    assert timing.point_cap(budget.MAX_CREASES) * budget.MAX_CREASES \
        <= timing.MAX_TRAJECTORY_VALUES


def test_a_plan_stops_at_its_deadline(paper_fold):
    with budget.limit(0.0, 'plan'), pytest.raises(budget.WorkStopped, match='plan'):
        planner.plan(paper_fold, QUERY_1, 'flat', method='manhattan', resolution=1e-4,
                     physical=False)


def cli(capsys, *args: str):
    """Exit status, stdout and stderr lines of the CLI run in this process."""
    status = main(list(args))
    out, err = capsys.readouterr()
    return status, out, err.splitlines()


PLAN = ('plan', '--tree', PAPER_TREE, '--start-diagonals-deg', '60,60,80',
        '--start-signs=+,-,-,-', '--goal', 'flat', '--linkage')
BAD_FLAGS = [(flag, text) for flag, field in (('--max-velocity', 'max_velocity'),
                                              ('--max-acceleration', 'max_acceleration'),
                                              ('--resolution', 'resolution'))
             for text in ['x', '', '1,2'] + [repr(float(v)) for v in _outside(RANGES[field][0])]]


@pytest.mark.parametrize('flag, text', BAD_FLAGS)
def test_the_cli_refuses_bad_values_with_one_line(capsys, tmp_path, flag, text):
    path = tmp_path / 'in.fold'
    path.write_text(json.dumps(fb.waterbomb_base(plane='xy', triangulate=True)))
    out_path = tmp_path / 'out.fold'
    for command in (PLAN, ('pattern', 'plan', str(path), '--goal', 'target', '--out',
                           str(out_path))):
        status, out, err = cli(capsys, *command, f'{flag}={text}')
        assert status == 2 and out == '' and len(err) == 1 and err[0].startswith('error: ')
        assert flag.lstrip('-').replace('-', '_') in err[0].replace('-', '_')
    assert not out_path.exists()


def test_the_cli_plans_at_the_extremes_without_warnings(capsys):
    status, out, err = cli(capsys, *PLAN, '--max-velocity=1000', '--max-acceleration=0.001',
                           '--resolution=1e-4')
    assert status == 0 and err == [] and 'trajectory: ' in out


def test_the_fuzzed_command_exits_2_in_a_process():
    out = subprocess.run([sys.executable, '-m', 'fold_planner', 'plan', '--start-diagonals-deg',
                          '60,60,80', '--start-signs=+,-,-,-', '--goal', 'flat',
                          '--max-velocity', '1e-300'], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 2 and out.stdout == ''
    assert out.stderr.splitlines() == ['error: max_velocity: 1e-300 rad/s is not in '
                                       '[0.001, 1000] rad/s']
