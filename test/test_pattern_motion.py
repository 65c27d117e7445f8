"""The many-vertex solver's building blocks against independent references, and timed
motions from folded states (the node's plans from its current state)."""

import numpy as np
import pytest
import scipy.sparse

import pattern_makers
from pattern_makers import fold_document, miura
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.pattern_motion import MIN_POINTS, plan_motion
from fold_planner.patterns.stacked_angles import StackedAngles
from fold_planner.planning.timing import RESOLUTION
from fold_planner.simplex.kinematics import CreaseAngles, wrap
from fold_planner.tolerances import IK_TOLERANCE


@pytest.fixture(scope='module')
def miura_3x3():
    return crease_pattern(read_fold(miura(3, 3, gamma=np.radians(65))))


@pytest.fixture(scope='module')
def folded(miura_3x3):
    """A motion from flat to 80 deg on a valley crease."""
    edge = int(next(e for e in miura_3x3.creases if miura_3x3.doc.edges_assignment[e] == 'V'))
    return edge, plan_motion(miura_3x3, {edge: np.radians(80)})


def test_stacked_angles_equal_every_vertex_own_linearisation(miura_3x3):
    rng = np.random.default_rng(5)
    folds = [v.fold for v in miura_3x3.vertices]
    wanted = [(k, i) for k, f in enumerate(folds) for i in range(f.n) if rng.random() < 0.7]
    stacked = StackedAngles(folds, wanted)
    for _ in range(5):
        betas = [f.sample(1, rng=rng).diagonals[0] for f in folds]
        signs = [rng.choice([-1, 1], size=f.n - 2) for f in folds]
        rho, jac = stacked.linearise(np.concatenate(betas), np.concatenate(signs))
        assert np.allclose(stacked.fold_angles(np.concatenate(betas), np.concatenate(signs)),
                           rho, atol=0.0)
        offsets = np.cumsum([0] + [f.dof for f in folds])
        for k, f in enumerate(folds):
            creases = sorted(i for kk, i in wanted if kk == k)
            if not creases:
                continue
            own_rho, own_jac = CreaseAngles(f, creases).linearise(betas[k], signs[k])
            rows = [stacked.index[(k, i)] for i in creases]
            assert np.allclose(rho[rows], own_rho, atol=1e-15)
            block = scipy.sparse.csr_matrix(jac)[rows][:, offsets[k]:offsets[k + 1]]
            assert np.allclose(block.toarray(), own_jac.toarray(), atol=1e-12)
            others = np.delete(np.arange(jac.shape[1]), np.arange(offsets[k], offsets[k + 1]))
            assert not scipy.sparse.csr_matrix(jac)[rows][:, others].count_nonzero()


@pytest.mark.parametrize('make', [lambda: miura(6, 6), lambda: pattern_makers.waterbomb(3, 3)])
def test_sparse_assembly_and_band_steps_equal_the_dense_ones(make):
    """The sparse Jacobian assembled from fixed places equals the dense one, and the
    Gauss-Newton step in band form (columns renumbered) solves the damped normal equations
    as a dense solve does."""
    from fold_planner.patterns.coupled import CoupledPattern
    from fold_planner.patterns.gauss_newton import BandedNormal, NEWTON_DAMPING
    pattern = crease_pattern(read_fold(make()))
    system = CoupledPattern(pattern)
    rng = np.random.default_rng(3)
    driven = {int(pattern.creases[0]): 0.4}
    for _ in range(3):
        x = np.concatenate([v.fold.sample(1, rng=rng).diagonals[0] for v in pattern.vertices])
        signs = [rng.choice([-1, 1], size=v.fold.n - 2) for v in pattern.vertices]
        r, jac = system.residual_function(signs, driven)(x)
        r_dense, jac_dense = system.residual_function(signs, driven, dense=True)(x)
        assert np.array_equal(r, r_dense) and np.allclose(jac.toarray(), jac_dense, atol=1e-15)
        band = BandedNormal(jac.indices, jac.indptr, jac.shape)
        assert band.usable
        normal = jac_dense.T @ jac_dense
        normal += NEWTON_DAMPING * normal.diagonal().max() * np.eye(len(x))
        step = band.step(jac.data, r)
        want = np.linalg.solve(normal, -jac_dense.T @ r)
        assert np.linalg.norm(normal @ step + jac_dense.T @ r) <= 1e-9 * np.linalg.norm(
            jac_dense.T @ r)
        assert np.linalg.norm(jac_dense @ step + r) <= np.linalg.norm(jac_dense @ want + r) \
            + 1e-9


def test_the_solver_angles_of_a_state_equal_its_forward_kinematics(miura_3x3, folded):
    for state in folded[1].states[1::7]:
        x, system = np.concatenate(state.diagonals), state.system    # the state's charts
        assert system.pattern.doc is miura_3x3.doc
        quick = system.quick_state(x, state.signs)
        sure = system.state(x, state.signs)
        assert np.abs(wrap(quick.fold_angles - sure.fold_angles)).max() < 1e-12
        assert sure.coupling_residual <= IK_TOLERANCE


@pytest.mark.parametrize('kept', [2, 3, MIN_POINTS, None])
def test_motions_from_a_folded_state_go_on_or_back_the_way_it_came(miura_3x3, folded, kept):
    """From the state at point ``kept - 1`` of a motion (the node's state after a cancel):
    straight on to another goal, or back to flat the way it came, at rest at both ends;
    short pieces are timed too."""
    edge, motion = folded
    back = motion.states[:kept] if kept else motion.states
    other = int(next(e for e in miura_3x3.creases if miura_3x3.doc.edges_assignment[e] == 'M'))
    for goal in ({}, {other: np.radians(-50)}):
        again = plan_motion(miura_3x3, goal, back=back, max_velocity=2.0,
                            max_acceleration=4.0)
        assert np.all(np.diff(again.times) > 0)
        assert again.duration >= again.time_optimal_bound > 0
        assert np.allclose(again.positions[0], back[-1].fold_angles[miura_3x3.creases])
        assert np.allclose(again.velocities[[0, -1]], 0.0)
        if goal:                                   # straight on, never through flat
            assert again.target_error < 1e-9 and again.origin == tuple(back)
            assert not np.any(np.all(np.abs(again.positions[1:]) < 1e-9, axis=1))
            path = again.path_from_flat
            assert path[0] is back[0] and path[-1] is again.states[-1]
        else:                                      # back the way it came, at rest at flat
            assert len(again.states) == len(back) and not again.origin
            assert np.allclose(again.positions[-1], 0.0)
        assert np.abs(np.diff(again.positions, axis=0)).max() <= RESOLUTION * (1 + 1e-9)


@pytest.mark.parametrize('degrees, resolution', [(30, 0.01), (30, 0.02), (-100, 0.02)])
def test_no_crease_turns_by_more_than_the_resolution(miura_3x3, degrees, resolution):
    letter = 'V' if degrees > 0 else 'M'
    edge = int(next(e for e in miura_3x3.creases
                    if miura_3x3.doc.edges_assignment[e] == letter))
    motion = plan_motion(miura_3x3, {edge: np.radians(degrees)}, resolution=resolution)
    assert np.abs(np.diff(motion.positions, axis=0)).max() <= resolution * (1 + 1e-9)
    assert motion.target_error < 1e-9


def test_a_sheet_of_hinges_alone_folds_in_steps():
    """No interior vertex: two squares on one valley hinge."""
    doc = fold_document(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0], [2, 1]]),
                        [[0, 1, 2, 3], [1, 4, 5, 2]], lambda u, v: 'V')
    pattern = crease_pattern(read_fold(doc))
    motion = plan_motion(pattern, {int(pattern.creases[0]): np.radians(30)})
    assert motion.target_error == 0.0 and len(motion.states) > 20
    assert np.abs(np.diff(motion.positions, axis=0)).max() <= RESOLUTION * (1 + 1e-9)


@pytest.mark.parametrize('letter', ['V', 'M'])
def test_a_miura_ori_folds_flat_to_plus_minus_pi(letter):
    """Fully folded: every crease ends at +pi (valley) or -pi (mountain), never wrapped to
    the other sign, and the trajectory never passes +-pi."""
    pattern = crease_pattern(read_fold(miura(3, 3)))
    edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == letter))
    motion = plan_motion(pattern, {edge: np.pi if letter == 'V' else -np.pi})
    letters = pattern.doc.edges_assignment[pattern.creases]
    final = motion.positions[-1]
    assert np.allclose(final, np.where(letters == 'V', np.pi, -np.pi), atol=1e-9)
    assert np.all(np.abs(motion.positions) <= np.pi + 1e-12)
    assert np.allclose(motion.states[-1].fold_angles[pattern.creases], final, atol=1e-12)


def test_a_pattern_with_rounded_coordinates_folds_within_a_raised_tolerance():
    """Coordinates with 1e-7 m of noise: a Miura-ori that is no longer exactly rigid (its
    least residual is about the noise).  Refused at the default tolerance; within 1e-6 rad
    it folds, the residual measured and reported."""
    from fold_planner.errors import PlanningError
    rng = np.random.default_rng(11)
    doc = miura(3, 3)
    doc['vertices_coords'] = (np.array(doc['vertices_coords'])
                              + rng.normal(scale=1e-7, size=(16, 2))).tolist()
    pattern = crease_pattern(read_fold(doc))
    edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
    with pytest.raises(PlanningError):
        plan_motion(pattern, {edge: 1.0})
    motion = plan_motion(pattern, {edge: 1.0}, tolerance=1e-6)
    assert 1e-9 < motion.coupling_residual <= 1e-6 and motion.target_error <= 1e-6
    from fold_planner.patterns import pattern_kinematics as pk
    tree = pk.panel_tree(pattern)
    for state in motion.states[::10]:
        rot, shift = pk.panel_poses(pattern, state.fold_angles, tree)
        assert pk.closure_residual(pattern, state.fold_angles, tree, rot, shift) < 1e-5
    with pytest.raises(ValueError, match='tolerance'):
        plan_motion(pattern, {edge: 1.0}, tolerance=0.1)


@pytest.mark.parametrize('make, letter, angle', [
    (lambda: miura(3, 3), 'V', 1.0), (lambda: pattern_makers.waterbomb(3, 3), 'V', 0.5)])
def test_a_full_target_is_reached_by_its_leading_creases(make, letter, angle):
    """The end of a planned motion as a full target (every crease's angle, as a FOLD file's
    target): driving every crease in proportion asks for configurations that do not exist
    (it failed after 69 s on the Miura-ori, 493 s on the waterbomb); driven by the creases
    that fix the configuration there, the rest solved, it arrives at every crease, every
    state checked in 3D."""
    from pattern_checks import check_state
    from fold_planner.patterns.coupled import CoupledPattern
    from fold_planner.patterns.target_leaders import leaders
    pattern = crease_pattern(read_fold(make()))
    edge = int(next(e for e in pattern.shared if pattern.doc.edges_assignment[e] == letter))
    end = plan_motion(pattern, {edge: angle}).states[-1]
    goal = {int(e): float(end.fold_angles[e]) for e in pattern.creases}
    system = CoupledPattern(pattern)
    lead, closure = leaders(system, goal)
    assert 0 < len(lead) == end.system.freedom(end) < len(goal) and closure < 1e-9
    motion = plan_motion(pattern, goal)
    assert motion.target_error < 1e-9
    for state in motion.states[1::5] + [motion.states[-1]]:
        check_state(pattern, state, {})
    assert np.abs(wrap(motion.states[-1].fold_angles - end.fold_angles)).max() < 1e-9
