"""Second-order directions at the flat state and the bounded solve of large patterns,
against independent references: closure measured from panels placed in 3D, and scipy's
own bounded least squares."""

import numpy as np
import pytest
import scipy.optimize
import scipy.sparse

from pattern_checks import check_state
from pattern_makers import miura
from fold_planner.patterns import pattern_kinematics as pk
from fold_planner.patterns.bounded_lm import bounded_lm
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.flat_cone import FlatCone
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.generators import waterbomb
from fold_planner.patterns.joint_start import solver_of
from fold_planner.patterns.pattern_solve import solve_pattern


def _closure(pattern, rho: np.ndarray) -> float:
    """Closure (m) of the panels placed in 3D from crease angles ``rho`` (C,)."""
    angles = np.zeros(len(pattern.doc.edges_vertices))
    angles[pattern.creases] = rho
    tree = pk.panel_tree(pattern)
    poses = pk.panel_poses(pattern, angles, tree)
    return float(pk.closure_residual(pattern, angles, tree, *poses))


@pytest.mark.parametrize('make', [lambda: waterbomb(3, 3), lambda: miura(3, 3)])
def test_a_second_order_direction_closes_to_third_order(make):
    """Scaled by t, a direction meeting the flat cone's conditions closes like t^3 (halving
    t divides the closure by about 8); one meeting only the linear ones, like t^2."""
    pattern = crease_pattern(read_fold(make()))
    cone = FlatCone(solver_of(pattern))
    letters = pattern.doc.edges_assignment[pattern.creases]
    edge = int(next(e for e in pattern.shared if pattern.doc.edges_assignment[e] == 'V'))
    u = cone.direction({edge: 1.0}, np.random.default_rng(2))
    assert u is not None and u[solver_of(pattern).column[edge]] == 1.0
    assert np.all(u[letters == 'M'] <= 0) and np.all(u[letters == 'V'] >= 0)
    ratios = [_closure(pattern, t * u) / _closure(pattern, t / 2 * u) for t in (0.02, 0.01)]
    assert all(6.0 < ratio < 10.0 for ratio in ratios)
    linear = scipy.sparse.csr_matrix(cone.residual(u)[1][:2 * cone.vertices].toarray())
    kernel = np.linalg.svd(linear.toarray())[2][np.linalg.matrix_rank(linear.toarray()):]
    w = kernel.T @ np.random.default_rng(3).normal(size=len(kernel))  # linear ones only
    assert np.abs(cone.residual(w)[0][:2 * cone.vertices]).max() < 1e-12
    ratio = _closure(pattern, 0.01 * w) / _closure(pattern, 0.005 * w)
    assert 3.0 < ratio < 5.0


def test_the_first_step_of_a_6x6_waterbomb_is_solved_from_its_flat_cone():
    """Edge 5 (V) of the 6x6 waterbomb tessellation at 0.05 rad, the first step of a plan
    from flat: random starts near flat stalled (closure 1e-4..0.2); from a second-order
    direction it closes, every vertex exact, the assignment kept."""
    pattern = crease_pattern(read_fold(waterbomb(6, 6)))
    state = solve_pattern(CoupledPattern(pattern), {5: 0.05}, rng=0)
    check_state(pattern, state, {5: 0.05})


def test_the_bounded_solve_meets_scipy_on_a_box():
    """A sparse problem whose least-squares minimum lies on the box (some bounds active):
    the projected Levenberg-Marquardt finds the cost scipy's trf finds."""
    rng = np.random.default_rng(4)
    a = scipy.sparse.random(60, 40, density=0.1, random_state=5, format='csr') \
        + scipy.sparse.identity(60, format='csr')[:, :40]
    target = rng.normal(size=60)

    def fun(x: np.ndarray):
        r = a @ x + 0.1 * x[np.arange(60) % 40] ** 2 - target
        jac = a + scipy.sparse.csr_matrix((0.2 * x[np.arange(60) % 40],
                                           (np.arange(60), np.arange(60) % 40)),
                                          shape=(60, 40))
        return r, jac
    low, high = np.full(40, -0.3), np.full(40, 0.3)
    ours = bounded_lm(fun, np.zeros(40), low, high, 200)
    theirs = scipy.optimize.least_squares(lambda x: fun(x)[0], np.zeros(40),
                                          jac=lambda x: fun(x)[1].toarray(),
                                          bounds=(low, high), method='trf').x
    cost = [float(fun(x)[0] @ fun(x)[0]) for x in (ours, theirs)]
    assert np.all((low <= ours) & (ours <= high))
    assert np.sum(np.isclose(np.abs(theirs), 0.3)) >= 5           # bounds are active
    assert cost[0] <= cost[1] * (1 + 1e-9)
