"""Compiled kernels against the numpy engine and against invariants of their own."""

from typing import List, Tuple

import numpy as np
import pytest

from conftest import random_sector_angles, random_tree
from fold_planner.errors import FoldInputError
from fold_planner.geometry.spherical import apex_angle
from fold_planner.simplex import compiled, compiled_draws, kinematics
from fold_planner.simplex.construction_tree import balanced, from_triangles, make_tree
from fold_planner.simplex.stretch import DStretch

EXACT = 1e-12


def _cases(seed: int, count: int) -> List[DStretch]:
    """``count`` non-empty DStretches, n in 4..60, developable and conical, over fans,
    balanced and random trees."""
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        n = 4 + k if k < 4 else int(rng.integers(4, 61))
        tree = [make_tree(f'fan:{int(rng.integers(n))}', n), balanced(n),
                make_tree(random_tree(rng, n), n)][k % 3]
        stretch = DStretch(random_sector_angles(rng, n, developable=k % 2 == 0), tree)
        while stretch.is_empty:
            stretch = DStretch(random_sector_angles(rng, n, developable=k % 2 == 0), tree)
        cases.append(stretch)
    return cases


CASES = _cases(seed=11, count=12)
#: Sector angles whose DStretch is the single point beta = 1 (both triangles pinched).
PINCHED = DStretch(np.array([0.5, 0.5, 0.25, 1.25]), make_tree('fan:0', 4))


def _args(stretch: DStretch) -> Tuple:
    """The draw kernels' tree arguments of ``stretch``."""
    arrays = compiled.tree_arrays(stretch.tree)
    return (stretch.sector_angles, stretch.below, arrays.root_edge, arrays.parent,
            arrays.children)


def _draw(stretch: DStretch, count: int, rng, pull: bool = False) -> np.ndarray:
    """``compiled_draws.draw_random`` of ``stretch``, pulled to its Chebyshev centre or not;
    ``rng`` a kernel state (advanced) or a Generator (seeding one)."""
    centre = stretch.chebyshev_center[0] if pull else np.zeros(stretch.dimension)
    state = rng if isinstance(rng, np.ndarray) else compiled_draws.seeded(rng)
    return compiled_draws.draw_random(*_args(stretch), count, state, centre, pull)


def _state(seed: int) -> np.ndarray:
    """A kernel RNG state seeded from ``default_rng(seed)``."""
    return compiled_draws.seeded(np.random.default_rng(seed))


def _advanced(state: np.ndarray, steps: int) -> np.ndarray:
    """``state`` after ``steps`` uniforms (a copy)."""
    state = state.copy()
    for _ in range(steps):
        compiled_draws.uniform(state)
    return state


def _free_edges(stretch: DStretch) -> int:
    """Edges whose ``below`` interval is more than a point: one uniform each per draw."""
    return int(np.sum(stretch.below[:, 0] < stretch.below[:, 1]))


def test_pinched_stretch_is_drawn_at_its_point_and_draws_nothing():
    assert np.array_equal(PINCHED.below[4], [1.0, 1.0])
    rng = _state(0)
    draws = _draw(PINCHED, 5, rng)
    assert np.array_equal(draws, np.ones((5, 1)))
    assert np.array_equal(rng, _state(0))                         # no uniform consumed
    uniforms = np.random.default_rng(1).random((5, 3))
    assert np.array_equal(compiled_draws.draw_levels(*_args(PINCHED), uniforms),
                          PINCHED.draw(uniforms))


def test_three_creases_have_no_shape_parameters():
    stretch = DStretch(np.array([0.9, 1.0, 1.2]), make_tree('fan:0', 3))
    rng = np.random.default_rng(2)
    assert compiled_draws.draw_levels(*_args(stretch), rng.random((3, 4))).shape == (4, 0)
    assert _draw(stretch, 4, _state(2), pull=True).shape == (4, 0)
    lengths, signs = stretch.lengths(np.empty((2, 0))), np.array([[1], [-1]], dtype=np.int8)
    arrays = compiled.tree_arrays(stretch.tree)
    for ours in (compiled.crease_directions(arrays, lengths, signs, 1),
                 compiled.crease_directions(arrays._replace(fan=None), lengths, signs, 1)):
        assert np.abs(ours - kinematics.numpy_crease_directions(stretch.tree, lengths, signs, 1)
                      ).max() <= EXACT


@pytest.mark.parametrize('stretch', CASES, ids=lambda s: f'n{s.tree.n}-{s.tree.spec[:10]}')
def test_draw_levels_is_dstretch_draw(stretch):
    uniforms = np.random.default_rng(stretch.tree.n).random((2 * stretch.tree.n - 3, 40))
    uniforms[:, :4] = [0.0, 1.0 - 1e-16, 0.5, 1e-300]              # interval ends, middle
    got = compiled_draws.draw_levels(*_args(stretch), uniforms)
    assert got.shape == (40, stretch.dimension)
    assert np.abs(got - stretch.draw(uniforms)).max() <= EXACT


@pytest.mark.parametrize('stretch', CASES, ids=lambda s: f'n{s.tree.n}-{s.tree.spec[:10]}')
def test_generator_draws_are_in_dstretch_and_use_one_uniform_per_free_edge(stretch):
    rng = _state(5)
    draws = _draw(stretch, 70, rng, pull=True)                      # several blocks
    assert np.all(stretch.slacks(draws) >= -1e-9)
    assert np.all(stretch.contains(draws)) and draws.shape == (70, stretch.dimension)
    assert np.array_equal(draws, _draw(stretch, 70, _state(5), pull=True))
    steps = 70 * (_free_edges(stretch) + 1)                         # + 1: the pull
    assert np.array_equal(rng, _advanced(_state(5), steps))


def test_a_fan_draws_one_uniform_per_diagonal():
    fans = [s for s in CASES if s.tree.fan_anchor is not None]
    assert fans and all(_free_edges(s) == s.dimension for s in fans)


@pytest.mark.parametrize('spec', ['fan:3', 'balanced', 'random'])
def test_generator_draws_have_the_law_of_dstretch_draw(spec):
    rng = np.random.default_rng(21)
    n, count = 11, 6000
    tree = {'fan:3': make_tree('fan:3', n), 'balanced': balanced(n),
            'random': make_tree(random_tree(rng, n), n)}[spec]
    stretch = DStretch(random_sector_angles(rng, n, developable=True), tree)
    ours = _draw(stretch, count, rng)
    theirs = stretch.draw(rng.random((2 * n - 3, count)))
    spread = theirs.std(axis=0)
    error = 5 * spread * (2 / count) ** 0.5                         # 5 standard errors
    assert np.all(np.abs(ours.mean(axis=0) - theirs.mean(axis=0)) <= error)
    assert np.allclose(ours.std(axis=0), spread, rtol=0.08)
    pulled = _draw(stretch, count, rng, pull=True)
    centre = stretch.chebyshev_center[0]
    numpy_pulled = centre + rng.random((count, 1)) * (theirs - centre)
    assert np.all(np.abs(pulled.mean(axis=0) - numpy_pulled.mean(axis=0)) <= error)


def _deformations(stretch: DStretch, count: int, rng) -> Tuple[np.ndarray, np.ndarray]:
    """Lengths (count, 2 n - 3) of draws and random +-1 signs (count, n - 2)."""
    lengths = stretch.lengths(_draw(stretch, count, rng, pull=True))
    return lengths, rng.choice(np.array([-1, 1], dtype=np.int8), (count, stretch.tree.n - 2))


@pytest.mark.parametrize('stretch', CASES, ids=lambda s: f'n{s.tree.n}-{s.tree.spec[:10]}')
def test_placement_is_the_numpy_placement(stretch):
    tree, rng = stretch.tree, np.random.default_rng(3)
    lengths, signs = _deformations(stretch, 20, rng)
    arrays = compiled.tree_arrays(tree)
    assert np.abs(compiled.place_levels(arrays, lengths, signs)
                  - kinematics.place_tree(tree, lengths, signs)).max() <= EXACT
    base = int(rng.integers(-tree.n, tree.n))
    ours = compiled.crease_directions(arrays, lengths, signs, base,
                                      compiled.fan_table(stretch.sector_angles))
    numpy = kinematics.numpy_crease_directions
    assert np.abs(ours - numpy(tree, lengths, signs, base)).max() <= EXACT
    single = compiled.crease_directions(arrays, lengths[0], signs[0].astype(float))
    assert np.abs(single - numpy(tree, lengths[0], signs[0])).max() <= EXACT
    # invariants of any placement: unit vectors, the edge lengths and the signs reproduced
    assert np.allclose(np.linalg.norm(ours, axis=-1), 1.0, atol=1e-12)
    assert np.abs(kinematics.edge_lengths(tree, ours) - lengths).max() < 1e-9
    assert np.array_equal(np.sign(kinematics.triangle_determinants(tree, ours)), signs)


@pytest.mark.parametrize('stretch', [s for s in CASES if s.tree.fan_anchor is not None],
                         ids=lambda s: f'n{s.tree.n}-{s.tree.spec}')
def test_fan_placement_is_the_numpy_fan_placement(stretch):
    tree = stretch.tree
    lengths, signs = _deformations(stretch, 20, np.random.default_rng(4))
    arrays = compiled.tree_arrays(tree)
    expected = kinematics._place_fan(tree, lengths, signs)
    for table in (None, compiled.fan_table(stretch.sector_angles),
                  compiled.fan_table(stretch.sector_angles + 0.1)):     # a stale table
        assert np.abs(compiled.place_fan(arrays, lengths, signs, table) - expected).max() <= EXACT
    broadcast = compiled.place_fan(arrays, lengths, signs[0])
    assert np.abs(broadcast - kinematics._place_fan(tree, lengths, signs[0])).max() <= EXACT


def _folded_lengths(tree, sector_angles: np.ndarray, turns: np.ndarray) -> np.ndarray:
    """Edge lengths of a state with every crease on one great circle: crease ``i`` at polar
    angle ``sum(turns[:i] * alpha[:i])`` (``turns`` +-1 each), every triangle singular."""
    polar = np.concatenate([[0.0], np.cumsum(turns * sector_angles)[:-1]])
    gap = np.mod(np.abs(np.diff(polar[tree.edge_ends], axis=1)[:, 0]), 2 * np.pi)
    return np.minimum(gap, 2 * np.pi - gap)


@pytest.mark.parametrize('degrees, spec, turns', [
    ((90,) * 4, 'fan:0', (1,) * 4),                   # flat: diagonal (0, 2) at pi
    ((60, 60, 120, 120), 'fan:0', (1, -1, 1, -1)),    # folded kite: diagonal (0, 2) at 0
    ((45,) * 8, 'fan:0', (1,) * 8),                   # flat: diagonal (0, 4) at pi
    ((45,) * 8, 'balanced', (1, -1) * 4),             # zigzag: diagonals at 0 and 45 deg
    ((60,) * 6, '0,2,4;0,1,2;2,3,4;4,5,0', (1,) * 6)])      # flat, no diagonal at 0 or pi
def test_singular_and_super_singular_placements_are_the_numpy_ones(degrees, spec, turns):
    n = len(degrees)
    tree = balanced(n) if spec == 'balanced' else make_tree(spec, n)
    lengths = _folded_lengths(tree, np.radians(degrees), np.array(turns))[None]
    assert np.all(DStretch(np.radians(degrees), tree).singular(lengths[0, n:]))
    signs = np.array([np.zeros(n - 2), np.resize([1, -1, 0], n - 2)], dtype=np.int8)
    lengths = np.repeat(lengths, 2, axis=0)
    arrays = compiled.tree_arrays(tree)
    assert np.abs(compiled.place_levels(arrays, lengths, signs)
                  - kinematics.place_tree(tree, lengths, signs)).max() <= EXACT
    assert np.abs(compiled.crease_directions(arrays, lengths, signs)
                  - kinematics.numpy_crease_directions(tree, lengths, signs)).max() <= EXACT


@pytest.mark.parametrize('slack', [0.0, 4e-13, 3e-12, 1e-9, 1e-3])
def test_near_singular_triangles_snap_as_apex_angle_does(slack):
    # triangle (0, 1, 2) with diagonal (0, 2) at a0 + a1 - slack: half slack slack / 2
    tree = from_triangles(4, [[0, 1, 2], [0, 2, 3]])
    alpha = np.array([0.7, 0.9, 1.1, 1.2])
    lengths = np.concatenate([alpha, [alpha[0] + alpha[1] - slack]])[None]
    signs = np.array([[1, -1]], dtype=np.int8)
    theta = apex_angle(alpha[1], lengths[0, 4], alpha[0])
    assert (theta == 0.0) == (slack / 2 < compiled.SNAP)
    arrays = compiled.tree_arrays(tree)
    for ours, theirs in ((compiled.place_levels(arrays, lengths, signs),
                          kinematics.place_tree(tree, lengths, signs)),
                         (compiled.place_fan(compiled.tree_arrays(make_tree('fan:0', 4)),
                                             lengths, signs),
                          kinematics._place_fan(make_tree('fan:0', 4), lengths, signs))):
        assert np.abs(ours - theirs).max() <= EXACT


def test_bad_shapes_and_panels_are_named():
    arrays = compiled.tree_arrays(make_tree('fan:0', 5))
    with pytest.raises(FoldInputError, match='lengths, signs'):
        compiled.crease_directions(arrays, np.zeros(6), np.ones(3))
    with pytest.raises(FoldInputError, match='base_panel'):
        compiled.crease_directions(arrays, np.ones(7), np.ones(3), base_panel=5)
    with pytest.raises(FoldInputError, match='fan'):
        compiled.place_fan(compiled.tree_arrays(balanced(6)), np.ones(9), np.ones(4))
