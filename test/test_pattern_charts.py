"""Per-configuration charts and the Huffman-like grid, whose degree-4 crosses fold about one
of their lines: the chord along that line stays at pi, so a tree with it as a diagonal does
not determine the cross, and the configuration must be solved in the other chart.

Checked independently of the solver: every state in 3D (faces rigid, dihedral angles,
closure, assignment, no penetration), and the closed form of a 90-90-90-90 vertex (it folds
about one line: that line's two creases agree, the other two are flat).  Plans from flat of
the waterbomb tessellation, whose vertices are all super-singular at flat.
"""

import numpy as np
import pytest

from pattern_checks import check_state, placed
from pattern_makers import huffman_grid, miura, waterbomb
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import crease_pattern
from fold_planner.patterns.face_collision import penetrations
from fold_planner.patterns.fold_format import read_fold
from fold_planner.patterns.joint_start import vertex_directions, vertex_start
from fold_planner.patterns.pattern_charts import charts_at, KEEP, recharted
from fold_planner.patterns.pattern_motion import plan_motion
from fold_planner.patterns.pattern_path import fold_from_flat
from fold_planner.patterns.pattern_solve import solve_pattern
from fold_planner.planning.timing import RESOLUTION
from fold_planner.simplex.charts import tree_margin
from fold_planner.tolerances import REGULAR


def margin(state) -> float:
    """How far the diagonals of ``state`` are from 0 and pi, rad."""
    return float(np.min(np.minimum(state.stacked, np.pi - state.stacked), initial=np.inf))


def _grid(count: int):
    pattern = crease_pattern(read_fold(huffman_grid(count)))
    ends = pattern.doc.flat_coords[pattern.doc.edges_vertices[pattern.shared]][..., :2]
    diagonal = np.all(np.abs(ends[:, 0] - ends[:, 1]) > 0.5, axis=1)
    return pattern, CoupledPattern(pattern), int(pattern.shared[diagonal][0])


def test_the_grid_has_flat_foldable_vertices_of_degree_8_and_4():
    pattern = crease_pattern(read_fold(huffman_grid(6)))
    assert len(pattern.vertices) == 25
    degrees = sorted(v.fold.n for v in pattern.vertices)
    assert degrees == [4] * 12 + [8] * 13
    for v in pattern.vertices:
        sectors = v.fold.sector_angles
        assert abs(sectors[::2].sum() - np.pi) < 1e-12           # Kawasaki
        assert np.allclose(sectors, 2 * np.pi / v.fold.n)


@pytest.mark.parametrize('count, angle', [(4, 0.3), (4, 1.0), (6, 0.5)])
def test_a_huffman_like_grid_is_solved_with_its_crosses_folding_about_a_line(count, angle):
    pattern, system, edge = _grid(count)
    state = solve_pattern(system, {edge: angle}, rng=0)
    check_state(pattern, state, {edge: angle})
    directions = vertex_directions(pattern, state.fold_angles[pattern.creases])
    folding = 0
    for flat, chart, points in zip(pattern.vertices, state.system.pattern.vertices,
                                   directions):
        assert tree_margin(chart.fold.tree, points) >= REGULAR    # the state is determined
        if flat.fold.n != 4:
            continue
        rho = state.fold_angles[flat.edges]
        line = int(np.argmax(np.abs(rho))) % 2                    # the line that folds
        assert np.abs(rho[1 - line::2]).max() < 1e-9
        assert abs(rho[line] - rho[line + 2]) < 1e-9
        if abs(rho[line]) > 1e-6:
            folding += 1
            along = tree_margin(flat.fold.tree, points) < 1e-9    # its chord is that line
            assert along == (flat.fold.tree.diagonals[0][0] % 2 == line)
    assert folding > 0


def test_recharting_keeps_the_fold_and_leaves_regular_charts_alone():
    pattern, system, edge = _grid(4)
    state = solve_pattern(system, {edge: 0.3}, rng=0)
    assert recharted(state) is state                     # its charts are regular already
    assert charts_at(state.system, state.fold_angles[pattern.creases]) is state.system
    back = system.state(np.concatenate(system.flat.diagonals), system.flat.signs)
    assert back.system is system
    crosses = [k for k, v in enumerate(pattern.vertices) if v.fold.n == 4]
    rho = state.fold_angles[pattern.creases]
    charts = charts_at(system, rho)
    changed = [k for k in crosses
               if charts.pattern.vertices[k].fold is not pattern.vertices[k].fold]
    assert changed
    assert np.all(charts.pattern.exact <= pattern.exact)
    for k, (v, points) in enumerate(zip(charts.pattern.vertices,
                                        vertex_directions(pattern, rho))):
        assert tree_margin(v.fold.tree, points) >= min(
            KEEP, tree_margin(pattern.vertices[k].fold.tree, points))


def _worst_charts(pattern, state):
    """``state`` in the charts of every vertex's worst regular fan there."""
    rho = state.fold_angles[pattern.creases]
    folds = []
    for v, points in zip(pattern.vertices, vertex_directions(pattern, rho)):
        fans = [v.fold.with_tree(f'fan:{k}') for k in range(v.fold.n)]
        folds.append(min((f for f in fans if tree_margin(f.tree, points) >= REGULAR),
                         key=lambda f: tree_margin(f.tree, points)))
    poor = CoupledPattern(pattern.with_folds(folds))
    return poor, poor.state(*vertex_start(poor, rho, 0.0, np.random.default_rng(0)))


def test_a_state_carried_into_better_charts_keeps_its_fold_angles():
    """A configuration whose worst regular charts leave a vertex little room (the first of
    a few solves that has one) is carried into charts with room, its fold angles kept."""
    pattern, system, edge = _grid(4)
    for seed in range(8):
        state = solve_pattern(system, {edge: 0.5}, rng=seed)
        poor, start = _worst_charts(pattern, state)
        if margin(start) < KEEP:
            break
    assert margin(start) < KEEP
    assert np.abs(start.fold_angles - state.fold_angles).max() < 1e-9
    moved = recharted(start, 2 * state.fold_angles)
    assert moved.system is not poor and margin(moved) >= KEEP
    assert np.abs(moved.fold_angles - state.fold_angles).max() < 1e-9
    check_state(pattern, moved, {edge: 0.5})


def _checked_path(pattern, states, edge: int, angle: float) -> None:
    """Every state of a path from flat to ``angle`` on ``edge`` checked in 3D, no two faces
    penetrating."""
    assert abs(states[-1].fold_angles[edge] - angle) < 1e-9
    for state in states[1:]:
        check_state(pattern, state, {})
        assert not penetrations(pattern, placed(pattern, state)[0]).size


@pytest.mark.parametrize('rows, letter, degrees', [(2, 'V', 30), (3, 'M', -30), (3, 'V', 30)])
def test_a_waterbomb_folds_from_flat_keeping_its_assignment(rows, letter, degrees):
    """Every vertex is super-singular at flat and the sheet has many free modes: steps that
    would take a crease past 0 are solved with the assignment as bounds, creases held flat
    where they must be."""
    pattern = crease_pattern(read_fold(waterbomb(rows, rows)))
    edge = int(next(e for e in pattern.shared if pattern.doc.edges_assignment[e] == letter))
    states = fold_from_flat(CoupledPattern(pattern), {edge: np.radians(degrees)})
    _checked_path(pattern, states, edge, np.radians(degrees))
    assert len({id(s.system) for s in states}) > 1                 # it changed charts


def test_a_waterbomb_path_that_stops_on_one_branch_from_flat_is_found_on_another():
    """Edge 20 of the 3x3 waterbomb (M, -0.5 rad): the first branch from flat needs edge 8
    (M) above 0 at 20% of the way; another start of the first step folds all the way."""
    pattern = crease_pattern(read_fold(waterbomb(3, 3)))
    system = CoupledPattern(pattern)
    with pytest.raises(NoPathError, match='stops at 20% of the way: edge 8 '):
        fold_from_flat(system, {20: -0.5}, tries=1)
    states = fold_from_flat(system, {20: -0.5})
    _checked_path(pattern, states, 20, -0.5)


@pytest.mark.parametrize('make, letter, degrees', [
    (lambda: miura(3, 3), 'V', (70, 40, 120)), (lambda: waterbomb(2, 2), 'M', (-20, -35)),
    (lambda: huffman_grid(4), None, (45, 20, 60))])
def test_motions_between_folded_states_go_straight_without_unfolding(make, letter, degrees):
    """From flat to the first angle, then straight on to each next one (never through flat):
    every state checked in 3D with no penetration, the driven crease moving monotonically
    between the two angles, and the path from flat carried on."""
    pattern = crease_pattern(read_fold(make()))
    edge = 18 if letter is None else int(next(e for e in pattern.shared
                                              if pattern.doc.edges_assignment[e] == letter))
    motion = plan_motion(pattern, {edge: np.radians(degrees[0])})
    for a, b in zip(degrees, degrees[1:]):
        back = motion.path_from_flat
        motion = plan_motion(pattern, {edge: np.radians(b)}, back=back)
        assert motion.origin == back and motion.target_error < 1e-9
        _checked_path(pattern, motion.states, edge, np.radians(b))
        q = np.degrees(motion.positions[:, pattern.creases.tolist().index(edge)])
        assert np.all(np.diff(q) * np.sign(b - a) >= -1e-9)
        assert np.abs(np.diff(motion.positions, axis=0)).max() <= RESOLUTION * (1 + 1e-9)
    assert not np.any(motion.path_from_flat[0].fold_angles)
    if letter == 'M':
        # -35 to -10 deg: the straight path stops (a valley crease would go below 0 at the
        # end), so the motion goes back through flat the way it came, and on
        back = motion.path_from_flat
        motion = plan_motion(pattern, {edge: np.radians(-10)}, back=back)
        assert motion.target_error < 1e-9
        _checked_path(pattern, motion.states, edge, np.radians(-10))
        if not motion.origin:
            assert np.allclose(motion.positions[len(back) - 1], 0.0)


def test_a_waterbomb_motion_is_timed_within_the_resolution_and_refuses_a_wrong_side():
    pattern = crease_pattern(read_fold(waterbomb(2, 2)))
    edge = int(next(e for e in pattern.shared if pattern.doc.edges_assignment[e] == 'M'))
    motion = plan_motion(pattern, {edge: np.radians(-20)})
    assert motion.target_error < 1e-9
    _checked_path(pattern, motion.states, edge, np.radians(-20))
    assert np.abs(np.diff(motion.positions, axis=0)).max() <= RESOLUTION * (1 + 1e-9)
    with pytest.raises(FoldInputError, match=f'edge {edge} \\(M\\) at \\+20 deg breaks'):
        plan_motion(pattern, {edge: np.radians(20)})
    with pytest.raises(FoldInputError, match=f'edge {edge} at nan rad is not a finite'):
        plan_motion(pattern, {edge: float('nan')})
    rounded = plan_motion(pattern, {edge: 1e-9})            # a writer's rounding of 0: flat
    assert rounded.target_error == pytest.approx(1e-9) and len(rounded.states) == 1


@pytest.mark.parametrize('count, degrees', [(4, 45), (6, -30)])
def test_a_huffman_like_grid_folds_from_flat_with_its_crosses_about_a_line(count, degrees):
    pattern, system, edge = _grid(count)
    states = fold_from_flat(system, {edge: np.radians(degrees)})
    _checked_path(pattern, states, edge, np.radians(degrees))
    crosses = [v for v in pattern.vertices if v.fold.n == 4]
    for state in states[1:]:
        for v in crosses:
            rho = state.fold_angles[v.edges]
            assert min(np.abs(rho[0::2]).max(), np.abs(rho[1::2]).max()) < 1e-9


@pytest.mark.parametrize('maker', ['miura', 'grid'])
def test_refining_a_path_keeps_its_points_and_meets_the_resolution(maker):
    """Points inserted between a coarse path's (``plan``'s finer passes): the coarse states
    stay, in order, every new one is checked in 3D, and no crease turns by more than asked
    (a path with many free modes keeps its way instead of being planned again)."""
    from pattern_makers import miura
    from fold_planner.patterns.path_refinement import refined
    if maker == 'miura':
        pattern = crease_pattern(read_fold(miura(3, 3)))
        edge = int(next(e for e in pattern.creases if pattern.doc.edges_assignment[e] == 'V'))
        system = CoupledPattern(pattern)
    else:
        pattern, system, edge = _grid(4)
    goal = {edge: np.radians(45)}
    coarse = fold_from_flat(system, goal, 0.05)
    fine = coarse
    for _ in range(3):        # as plan's passes: a point found by a bounded step may not
        fine = refined(fine, goal, 0.02)          # lie on the chord, and is refined again
        assert fine is not None
        if np.abs(np.diff([s.fold_angles for s in fine], axis=0)).max() <= 0.02:
            break
    assert len(fine) > 2 * len(coarse)
    assert [s for s in fine if any(s is c for c in coarse)] == coarse
    rho = np.array([s.fold_angles[pattern.creases] for s in fine])
    assert np.abs(np.diff(rho, axis=0)).max() <= 0.02
    _checked_path(pattern, fine, edge, np.radians(45))
