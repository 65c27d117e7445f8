"""Patterns whose interior vertices form a tree with every shared crease an exact coupling:
configurations and paths with no equation solving (DESIGN.md section 3, Fig. 7).

Checked independently of the solver, from the panels placed in 3D: every face rigid, the
fold angles measured as dihedral angles, closure, the assignment, no penetration, each
shared ear diagonal equal to the angle between its two creases in 3D, and the spherical law
of cosines at the shared crease with the measured fold angle."""

import numpy as np
import pytest

from pattern_checks import check_state, placed
from pattern_makers import bird_tree, miura
from fold_planner.patterns import pattern_kinematics as pk
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.exact_forest import exact_forest
from fold_planner.patterns.face_collision import penetrations
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.pattern_sample import sample_pattern


def _chain(seed: int) -> dict:
    """A degree-4 chain: a Miura-ori strip of 5 interior vertices, each moved at random by
    up to 0.08 m (generic vertices, no longer flat-foldable), every crease U."""
    doc = miura(2, 6, letters=('U', 'U'))
    coords = np.array(doc['vertices_coords'])
    coords[8:13] += np.random.default_rng(seed).uniform(-0.08, 0.08, (5, 2))
    doc['vertices_coords'] = coords.tolist()
    return doc


@pytest.fixture(scope='module', params=['bird 0', 'bird 1', 'chain 0', 'chain 1'])
def tree(request):
    """A bird-base-like tree or a degree-4 chain: its FOLD dict, coupled system and exact
    sampler."""
    kind, seed = request.param.split()
    doc = bird_tree(rng=int(seed)) if kind == 'bird' else _chain(int(seed))
    system = CoupledPattern(crease_pattern(read_fold(doc)))
    return doc, system, exact_forest(system)


def _other_end(pattern, vertex, i: int) -> int:
    a, b = pattern.doc.edges_vertices[vertex.edges[i]]
    return int(b if a == vertex.vertex else a)


def _ears_in_3d(system, state, coords) -> None:
    """At each end of every shared crease: the ear diagonal is the 3D angle between the
    creases beside it, and ``cos d = cos a cos b - sin a sin b cos rho`` (rho measured)."""
    pattern = system.pattern
    measured = dict(zip(pattern.creases.tolist(), pk.measured_fold_angles(pattern, coords)))
    for e in pattern.shared.tolist():
        for k, i in system.seen[e]:
            vertex = pattern.vertices[k]
            n, alpha = vertex.fold.n, vertex.fold.sector_angles
            u, w = (coords[_other_end(pattern, vertex, c)] - coords[vertex.vertex]
                    for c in ((i - 1) % n, (i + 1) % n))
            angle = np.arccos(np.clip(u @ w / np.linalg.norm(u) / np.linalg.norm(w), -1, 1))
            diagonal = state.diagonals[k][vertex.fold.tree.edge_id((i - 1) % n,
                                                                   (i + 1) % n) - n]
            assert abs(angle - diagonal) < 1e-7
            a, b = alpha[i - 1], alpha[i]
            assert abs(np.cos(diagonal) - np.cos(a) * np.cos(b)
                       + np.sin(a) * np.sin(b) * np.cos(measured[e])) < 1e-9


def test_trees_of_vertices_are_all_exact(tree):
    """The bird tree: a centre of degree 8 and four degree-4 vertices; the chain: five
    degree-4 vertices in a row.  Each shared crease is an ear of both trees; no two creases
    of a vertex run straight through it."""
    doc, system, forest = tree
    pattern = system.pattern
    degrees = [8, 4, 4, 4, 4] if len(doc['faces_vertices']) == 16 else [4] * 5
    assert [v.fold.n for v in pattern.vertices] == degrees
    assert (pattern.exact_couplings, pattern.numerical_couplings) == (4, 0)
    assert forest is not None and sorted(forest.parent) == [1, 2, 3, 4]
    for e in pattern.shared.tolist():
        for k, i in system.seen[e]:
            n = pattern.vertices[k].fold.n
            tris = {tuple(t) for t in pattern.vertices[k].fold.tree.triangles.tolist()}
            assert tuple(sorted(((i - 1) % n, i, (i + 1) % n))) in tris
    for vertex in pattern.vertices:
        alpha = vertex.fold.sector_angles
        spans = [alpha[np.arange(i, j) % len(alpha)].sum()
                 for i in range(len(alpha)) for j in range(i + 1, i + len(alpha))]
        assert np.min(np.abs(np.array(spans) - np.pi)) > 1e-3


def test_exact_draws_close_at_every_vertex_with_no_equation_solving(tree):
    _, system, forest = tree
    rng = np.random.default_rng(3)
    folded = 0
    for _ in range(12):
        x, signs = forest.draw(rng)
        assert np.max(system.a @ x - system.b) <= 1e-12          # every vertex in DStretch
        state = system.state(x, signs)
        assert state.coupling_residual < 1e-12
        check_state(system.pattern, state, {})
        coords = placed(system.pattern, state)[0]
        _ears_in_3d(system, state, coords)
        folded += np.abs(state.fold_angles[system.pattern.shared]).min() > 0.1
    assert folded >= 6                                            # draws are not near flat


def test_exact_paths_stay_in_every_dstretch_and_fold_the_shared_creases_monotonically(tree):
    """From flat to a draw: every point exact, each shared crease's |fold angle| monotone."""
    _, system, forest = tree
    rng = np.random.default_rng(4)
    flat = np.concatenate(system.flat.diagonals)
    for _ in range(4):
        x, signs = forest.draw(rng)
        points = forest.segment(flat, x, np.linspace(0.0, 1.0, 41))
        assert np.abs(points[0] - flat).max() < 1e-12 and np.abs(points[-1] - x).max() < 1e-9
        assert np.max(system.a @ points.T - system.b[:, None]) <= 1e-12
        states = system.states(points, signs, [{}] * len(points))
        assert max(s.coupling_residual for s in states) < 1e-12
        shared = np.abs([s.fold_angles[system.pattern.shared] for s in states])
        assert np.all(np.diff(shared, axis=0) >= -1e-12)
        for state in states[::10]:
            check_state(system.pattern, state, {})


def test_samples_keep_an_assignment_and_do_not_penetrate(tree):
    """The assignment of one exact configuration (M where it folds negative, V positive):
    every sample keeps it, closes exactly and has no two faces penetrating."""
    doc, system, forest = tree
    rng = np.random.default_rng(5)
    state = next(s for s in (system.state(*forest.draw(rng)) for _ in range(50))
                 if not penetrations(system.pattern, placed(system.pattern, s)[0]).size)
    rho = state.fold_angles
    letters = ['B' if letter == 'B' else 'V' if rho[e] > 0 else 'M'
               for e, letter in enumerate(doc['edges_assignment'])]
    doc = dict(doc, edges_assignment=letters)
    pattern = crease_pattern(read_fold(doc))
    samples = sample_pattern(pattern, 6, rng=6)
    assert len(samples) == 6
    for sample in samples:
        check_state(pattern, sample, {})
        assert not penetrations(pattern, placed(pattern, sample)[0]).size


def test_a_row_of_miura_vertices_is_sampled_exactly_on_its_closed_form():
    """A degree-4 chain (a Miura-ori strip): all exact; every sample keeps M/V, and its
    zigzag creases fold alike, ``tan(|rho_straight| / 2) = cos(gamma) tan(|rho_zigzag| / 2)``."""
    gamma = np.radians(65.0)
    pattern = crease_pattern(read_fold(miura(2, 6, gamma)))
    system = CoupledPattern(pattern)
    assert exact_forest(system) is not None and pattern.numerical_couplings == 0
    ends = pattern.doc.edges_vertices[pattern.creases] // 7
    zigzag = ends[:, 0] != ends[:, 1]
    for sample in sample_pattern(pattern, 5, rng=7):
        rho = np.abs(check_state(pattern, sample, {}))
        assert np.ptp(rho[zigzag]) < 1e-9
        assert np.abs(np.tan(rho[~zigzag] / 2)
                      - np.cos(gamma) * np.tan(rho[zigzag][0] / 2)).max() < 1e-9


def test_patterns_with_numerical_couplings_have_no_exact_sampler():
    assert exact_forest(CoupledPattern(crease_pattern(read_fold(miura(3, 3))))) is None


def test_a_full_target_is_reached_on_the_exact_path(tree):
    """Every crease's angle of a valid configuration as the goal: the plan is the exact
    path (coupling residual at rounding, no crease turning by more than the resolution),
    every point checked in 3D, the target met to rounding."""
    from fold_planner.patterns.pattern_motion import plan_motion
    _, system, _ = tree
    pattern = system.pattern
    target = sample_pattern(pattern, 1, rng=8)[0].fold_angles
    motion = plan_motion(pattern, {int(e): float(target[e]) for e in pattern.creases},
                         resolution=0.02)
    assert motion.target_error < 1e-12 and motion.coupling_residual < 1e-11
    assert np.abs(np.diff(motion.positions, axis=0)).max() <= 0.02 + 1e-12
    assert np.abs(motion.states[-1].fold_angles - target).max() < 1e-12
    for state in motion.states[::7] + motion.states[-1:]:
        check_state(pattern, state, {})
        assert not penetrations(pattern, placed(pattern, state)[0]).size


def test_a_rounded_target_ends_at_an_exact_configuration_near_it(tree):
    """The target's angles rounded to 1e-4 deg (a file's few decimals) no longer close: the
    exact path ends at an exact configuration near it (each child's ear from its parent, so
    a vertex next to singular amplifies the rounding), its miss measured."""
    from fold_planner.patterns.pattern_motion import plan_motion
    _, system, _ = tree
    pattern = system.pattern
    target = np.radians(np.round(np.degrees(sample_pattern(pattern, 1, rng=8)[0].fold_angles),
                                 4))
    motion = plan_motion(pattern, {int(e): float(target[e]) for e in pattern.creases})
    assert 1e-9 < motion.target_error < 1e-3 and motion.coupling_residual < 1e-11
    assert motion.target_error == pytest.approx(
        np.abs(motion.states[-1].fold_angles - target)[pattern.creases].max(), abs=1e-15)
    check_state(pattern, motion.states[-1], {})


def test_a_full_target_whose_exact_path_breaks_a_rule_is_refused_at_once():
    """A sampled target whose straight path from flat takes a crease through +-pi: refused
    with where and why (no minutes of continuation); a goal edge that is no crease is bad
    input."""
    import time
    from fold_planner.errors import FoldInputError, NoPathError
    from fold_planner.patterns.pattern_motion import plan_motion
    pattern = crease_pattern(read_fold(bird_tree(rng=2)))
    target = sample_pattern(pattern, 1, rng=1)[0].fold_angles
    goal = {int(e): float(target[e]) for e in pattern.creases}
    start = time.perf_counter()
    with pytest.raises(NoPathError, match='exact path from flat: the path stops at'):
        plan_motion(pattern, goal)
    assert time.perf_counter() - start < 30.0
    border = int(np.flatnonzero(pattern.doc.edges_assignment == 'B')[0])
    with pytest.raises(FoldInputError, match=f'edge {border}'):
        plan_motion(pattern, {**goal, border: 0.1})


@pytest.mark.parametrize('seed', [2, 9])
def test_a_target_whose_exact_path_leaves_the_assignment_is_reached_by_its_leading_creases(
        seed):
    """Bird-base trees given the M/V assignment of a sampled configuration: the straight
    path to it in DStretch takes a crease of the degree-8 centre to the wrong side next to
    flat (the first-order fold there is not the target's); driven by its leading creases
    from flat instead, the motion arrives at every crease, every state checked in 3D and
    the assignment kept all along."""
    from fold_planner.errors import StoppedPathError
    from fold_planner.patterns.pattern_motion import _exact_path, _exact_target, plan_motion
    pattern, goal = _assigned_bird(seed)
    system = CoupledPattern(pattern)
    with pytest.raises(StoppedPathError, match='at interior vertex 0'):
        _exact_path(system, _exact_target(system, goal), goal, 0.05, True)
    _check_arrival(pattern, plan_motion(pattern, goal).states, goal)


def _assigned_bird(seed: int):
    """A bird-base tree given the M/V assignment of a configuration sampled with ``seed``,
    and that configuration's fold angles as a full goal."""
    doc = bird_tree(rng=seed)
    rho = sample_pattern(crease_pattern(read_fold(doc)), 1, rng=seed)[0].fold_angles
    doc['edges_assignment'] = [('V' if rho[e] > 0 else 'M') if letter == 'U' else letter
                               for e, letter in enumerate(doc['edges_assignment'])]
    pattern = crease_pattern(read_fold(doc))
    return pattern, {int(e): float(rho[e]) for e in pattern.creases}


def _check_arrival(pattern, states, goal, resolution: float = 0.02) -> None:
    """A path from flat to ``goal``: every state checked in 3D (rigid faces, measured
    dihedral angles, closure, the assignment), no crease turning by more than
    ``resolution`` between two, arrival at every crease, the last state not penetrating."""
    assert not np.any(states[0].fold_angles)
    for state in states:
        check_state(pattern, state, {})
    rho = np.array([s.fold_angles[pattern.creases] for s in states])
    assert np.abs(np.diff(rho, axis=0)).max() <= resolution + 1e-12
    assert max(abs(states[-1].fold_angles[e] - a) for e, a in goal.items()) < 1e-9
    assert not len(penetrations(pattern, pk.vertex_coords(pattern, *pk.panel_poses(
        pattern, states[-1].fold_angles, pk.panel_tree(pattern)))))


def test_a_target_neither_straight_nor_led_is_reached_by_an_exact_detour():
    """Bird-base trees with the M/V assignment of a sampled target that neither the exact
    straight path (it leaves the assignment at once) nor the leading creases (no start)
    reach: exact legs do, from flat out along the thin horn of configurations that keep
    the assignment, then straight to the target in its stratum (or to a change of stratum
    on the way).  Seed 13 through
    ``plan_motion``, its first leg straight from flat past a cone direction; seed 23 by
    :func:`detour` alone, whose centre changes the side of one internal triangle on the
    way: the path passes from one stratum to the other where that triangle is flat."""
    from fold_planner.errors import StoppedPathError
    from fold_planner.patterns.exact_detour import detour
    from fold_planner.patterns.pattern_motion import _exact_path, _exact_target, plan_motion
    pattern, goal = _assigned_bird(13)
    system = CoupledPattern(pattern)
    with pytest.raises(StoppedPathError, match='at interior vertex 0'):
        _exact_path(system, _exact_target(system, goal), goal, 0.02, True)
    _check_arrival(pattern, plan_motion(pattern, goal).states, goal)
    pattern, goal = _assigned_bird(23)
    system = CoupledPattern(pattern)
    states = detour(system, *_exact_target(system, goal), goal, 0.02, True,
                    np.random.default_rng(0))
    _check_arrival(pattern, states, goal)
    assert len({tuple(np.concatenate(s.signs)) for s in states[1:]}) == 2
