"""The splines a trajectory controller fits through planned points stay within the limits.

ros2_control's joint_trajectory_controller (``joint_trajectory_controller/src/trajectory.cpp``,
``Trajectory::interpolate_between_points``) moves each joint between consecutive points
along a quintic through position, velocity and acceleration at both ends when the points
carry accelerations, and along a cubic through position and velocity when they carry only
velocities.  Both are written out here from their Hermite conditions, independently of
fold_planner, and evaluated densely on every interval of real plans: linkage plans of the
paper's fold and of random developable folds, physical plans from flat (the waterbomb base),
random per-crease limits.
"""

import numpy as np
import pytest

from conftest import PAPER_DEG, random_sector_angles
from fold_planner import SingleVertexFold
from fold_planner.planning.planner import plan
from fold_planner.planning.targets import FoldAngleGoal

PI = np.pi
WATERBOMB = (45, 90, 45, 45, 90, 45)
WATERBOMB_TARGET = (PI, -PI, -PI, PI, -PI, -PI)
#: Evaluation points per interval, both ends included.
SAMPLES = 49
#: Slack of the controller's splines over the limits.
SLACK = 1.05


def hermite(p0, v0, a0, p1, v1, a1, T):
    """Coefficients (6, ...) in powers of the time since the first point (s) of the quintic
    with position, velocity, acceleration ``p0, v0, a0`` at 0 and ``p1, v1, a1`` at ``T``.

    Without accelerations (``a0 = a1 = None``) the cubic through positions and velocities.
    """
    d = p1 - p0
    c = [p0, v0, np.zeros_like(d), np.zeros_like(d), np.zeros_like(d), np.zeros_like(d)]
    if a0 is None:
        c[2] = (3 * d - (2 * v0 + v1) * T) / T ** 2
        c[3] = (-2 * d + (v0 + v1) * T) / T ** 3
    else:
        c[2] = 0.5 * a0
        c[3] = (20 * d - (12 * v0 + 8 * v1) * T - (3 * a0 - a1) * T ** 2) / (2 * T ** 3)
        c[4] = (-30 * d + (16 * v0 + 14 * v1) * T + (3 * a0 - 2 * a1) * T ** 2) / (2 * T ** 4)
        c[5] = (12 * d - 6 * (v0 + v1) * T + (a1 - a0) * T ** 2) / (2 * T ** 5)
    return np.array(c)


def derivatives(coefficients, t):
    """Position, velocity, acceleration of polynomials ``coefficients`` (6, ...) at ``t``."""
    powers = t ** np.arange(6).reshape((6,) + (1,) * np.ndim(t))
    k = np.arange(6).reshape((6,) + (1,) * (coefficients.ndim - 1))
    c = coefficients
    position = np.einsum('k...,k...->...', c, powers)
    velocity = np.einsum('k...,k...->...', (k * c)[1:], powers[:-1])
    acceleration = np.einsum('k...,k...->...', (k * (k - 1) * c)[2:], powers[:-2])
    return position, velocity, acceleration


def controller_motion(traj, accelerations: bool):
    """Velocities and accelerations (SAMPLES, N - 1, n) of the controller's polynomials."""
    t = traj.time_from_start
    T = np.diff(t)[:, None]
    p, v, a = traj.positions, traj.velocities, traj.accelerations
    ends = (a[:-1], a[1:]) if accelerations else (None, None)
    c = hermite(p[:-1], v[:-1], ends[0], p[1:], v[1:], ends[1], T)
    tau = np.linspace(0.0, 1.0, SAMPLES)[:, None, None]
    _, vel, acc = derivatives(c[:, None], tau * T)
    return vel, acc


def rest_points(traj) -> np.ndarray:
    """Start, end and every waypoint (a point ending its segment)."""
    waypoints = np.flatnonzero(np.diff(traj.segment) != 0)
    return np.unique(np.concatenate([[0, len(traj.segment) - 1], waypoints]))


def check_controller(traj, vmax, amax) -> None:
    """Both of the controller's splines within the limits, rest points at rest."""
    t = traj.time_from_start
    assert t[0] == 0 and np.all(np.diff(t) > 0)
    for values in (t, traj.positions, traj.velocities, traj.accelerations):
        assert np.all(np.isfinite(values))
    rest = rest_points(traj)
    assert len(rest) == traj.segment[-1] + 2
    assert np.all(traj.velocities[rest] == 0) and np.all(traj.accelerations[rest] == 0)
    for accelerations in (True, False):
        vel, acc = controller_motion(traj, accelerations)
        assert np.all(np.abs(vel).max(axis=(0, 1)) <= SLACK * vmax)
        assert np.all(np.abs(acc).max(axis=(0, 1)) <= SLACK * amax)
    # without accelerations the cubics too leave and reach every rest point smoothly
    _, acc = controller_motion(traj, False)
    assert np.abs(acc[0, rest[:-1]]).max() <= 1e-6 * amax.max()
    assert np.abs(acc[-1, rest[1:] - 1]).max() <= 1e-6 * amax.max()
    assert traj.time_optimal_bound <= traj.duration <= 2.0 * traj.time_optimal_bound


def random_limits(rng: np.random.Generator, n: int):
    """Per-crease velocity (rad/s) and acceleration (rad/s^2) limits."""
    return rng.uniform(0.3, 2.0, n), rng.uniform(0.5, 5.0, n)


def test_hermite_polynomials_reproduce_their_degree():
    rng = np.random.default_rng(0)
    T = 0.7
    for degree, accelerations in ((5, True), (3, False)):
        exact = np.zeros((6, 4))
        exact[:degree + 1] = rng.normal(size=(degree + 1, 4))
        p0, v0, a0 = derivatives(exact, 0.0)
        p1, v1, a1 = derivatives(exact, T)
        ends = (a0, a1) if accelerations else (None, None)
        assert np.allclose(hermite(p0, v0, ends[0], p1, v1, ends[1], T), exact)


@pytest.mark.parametrize('seed', range(10))
def test_linkage_plans_follow_within_limits(seed):
    rng = np.random.default_rng(seed)
    if seed % 2:
        fold = SingleVertexFold(random_sector_angles(rng, int(rng.integers(5, 9)), True))
    else:
        fold = SingleVertexFold(np.radians(PAPER_DEG))
    start, other = fold.sample(2, rng=rng)
    goal = 'flat' if seed % 3 == 0 else other
    vmax, amax = random_limits(rng, fold.n)
    result = plan(fold, start, goal, method=('linear', 'manhattan', 'auto')[seed % 3],
                  max_velocity=vmax, max_acceleration=amax, physical=False)
    check_controller(result.trajectory, vmax, amax)


@pytest.mark.parametrize('vmax, amax', [(1.0, 2.0), (4.0, 0.3), (0.1, 8.0)])
def test_waterbomb_base_from_flat_follows_within_limits(vmax, amax):
    fold = SingleVertexFold(np.radians(WATERBOMB), assignment='VMMVMM')
    result = plan(fold, 'flat', FoldAngleGoal(dict(enumerate(WATERBOMB_TARGET))),
                  max_velocity=vmax, max_acceleration=amax)
    check_controller(result.trajectory, np.full(6, vmax), np.full(6, amax))


@pytest.mark.parametrize('resolution', [0.004, 0.2])
def test_fine_and_coarse_trajectories_follow_within_limits(resolution):
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    rng = np.random.default_rng(7)
    vmax, amax = random_limits(rng, fold.n)
    result = plan(fold, fold.sample(1, rng=rng)[0], 'flat', method='manhattan',
                  max_velocity=vmax, max_acceleration=amax, resolution=resolution,
                  physical=False)
    check_controller(result.trajectory, vmax, amax)
